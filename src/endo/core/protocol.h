/**
 * @file protocol.h
 * @brief The ENDO serial line protocol: lines in, one answer per line out, applied to a
 * Controller. docs/protocol.md is the reference for users; this is the implementation.
 *
 * Every non-blank line is answered with exactly one line, "ok ..." or "error: <reason>".
 * Validation happens before anything is applied, so a rejected line changes nothing. Lines
 * the robot sends on its own (watchdog, I2C errors, start-up) begin with "warning: " or
 * "info: " and never with "ok" or "error:".
 *
 * Portable: the firmware connects it to Serial and EEPROM, the host tests to buffers.
 */
#ifndef ENDO_CORE_PROTOCOL_H
#define ENDO_CORE_PROTOCOL_H

#include <stdint.h>

#include "calibration.h"
#include "command_parser.h"
#include "controller.h"
#include "decimal_text.h"

/// Firmware version reported by the "version" command.
#define ENDO_FIRMWARE_VERSION "1.2.0"
/// Protocol version: bumped when a command or an answer changes incompatibly (2: every intact
/// numbered line uses up its number, ",,," is answered, "input lost", the capability line).
#define ENDO_PROTOCOL_VERSION 2

namespace endo {

/// Where answers go (Serial on the board).
class TextSink {
 public:
  /// Writes length characters.
  virtual void write(const char* text, uint8_t length) = 0;

 protected:
  ~TextSink() {}
};

/**
 * Bytes a host may send before their answers arrive, on a board whose receive buffer holds
 * 63 bytes (the Arduino core's 64-byte ring): one less than it holds, so that a full buffer
 * always means a host sent more and bytes may have been lost (InputGaps).
 */
const uint8_t kDefaultInflightBudget = 62;

/**
 * Collects characters into lines. '\n' and '\r' end a line (so "\r\n" gives a line and a
 * blank one, which the protocol ignores). Characters past kMaxLineLength are dropped and the
 * line is reported as overflowed when its terminator arrives; a line during which bytes were
 * lost on the way in (markLost) is reported as lost.
 */
class LineAssembler {
 public:
  LineAssembler() : buffer_(), length_(0), overflowed_(false), lost_(false) {}
  /// Adds one character; true when it completed a line (read it, then call clear()).
  bool add(char c);
  const char* line() const { return buffer_; }
  uint8_t length() const { return length_; }
  bool overflowed() const { return overflowed_; }
  /// Bytes may be missing from the line being assembled (or, between lines, from the next).
  void markLost() { lost_ = true; }
  bool lost() const { return lost_; }
  void clear() {
    length_ = 0;
    overflowed_ = false;
    lost_ = false;
  }

 private:
  char buffer_[kMaxLineLength + 1];
  uint8_t length_;
  bool overflowed_;
  bool lost_;
};

/**
 * Finds where received bytes may have been lost. A receive buffer (Arduino's ring) drops what
 * arrives while it is full, and only reading empties it: so a buffer found full holds an
 * unbroken run of bytes, and bytes may be missing right after that run. Before every read,
 * pass the number of bytes the buffer holds (seen() when it is full); after the read, after()
 * says whether the byte just read is the first after such a gap, i.e. its line is damaged.
 * When gaps come faster than they are read past, every byte between the first and the last
 * counts as after a gap (more lines refused, never one too few).
 */
class InputGaps {
 public:
  InputGaps() : read_(0), from_(0), to_(0), pending_(false) {}
  /// The buffer was full with `held` bytes just before the next read.
  void seenFull(uint16_t held) {
    const uint16_t gap = static_cast<uint16_t>(read_ + held);
    if (!pending_) from_ = gap;
    to_ = gap;
    pending_ = true;
  }
  /// Call once per byte read; true when the byte follows a gap.
  bool afterRead() {
    const uint16_t index = read_++;
    if (!pending_ || static_cast<uint16_t>(index - from_) > static_cast<uint16_t>(to_ - from_)) {
      return false;
    }
    if (index == to_) pending_ = false;
    return true;
  }

 private:
  uint16_t read_;  ///< bytes read so far (wraps)
  uint16_t from_;  ///< first byte index after a gap
  uint16_t to_;    ///< last byte index after a gap
  bool pending_;
};

/// The line protocol in front of a Controller.
class Protocol {
 public:
  /**
   * @param controller the robot
   * @param out        where answers go
   * @param store      non-volatile memory for the calibration (may be null: no cal save/load)
   * @param store_base address of the calibration record in store
   */
  Protocol(Controller& controller, TextSink& out, ByteStore* store = 0, uint16_t store_base = 0);

  /**
   * Starts the controller, loads the calibration (warning and defaults when it is absent or
   * corrupt) and announces itself with an "info:" line.
   */
  Status begin(uint32_t now_ms);

  /// Feeds one received character; a completed line is handled at once.
  void receive(char c, uint32_t now_ms);

  /**
   * Bytes were lost before the next received character (InputGaps): the line it belongs to
   * is answered "error: input lost" and never executed, and its sequence number is not used.
   */
  void inputLost() { assembler_.markLost(); }

  /// The in-flight budget the capability line states (bytes; kDefaultInflightBudget).
  void setInflightBudget(uint8_t bytes) { inflight_budget_ = bytes; }

  /// Handles one line (without terminator); blank lines are ignored.
  void handleLine(const char* line, uint8_t length, uint32_t now_ms);

  /// Runs the controller and reports its events ("warning: watchdog ..."); call from loop().
  Event update(uint32_t now_ms);

  /// How the calibration in use was obtained at begin() or by the last "cal load".
  CalibrationStatus calibrationSource() const { return calibration_source_; }

 private:
  void execute(const Command& cmd, uint32_t now_ms);
  void putCapabilities();
  // Answers: beginReply(), the data, endReply(); or one of the fail...() calls.
  void beginReply(bool ok);
  void beginOkSpace();
  void endReply();
  void okEnd();
  void fail(const char* reason_P, uint8_t field = 0);
  void failStatus(Status status, uint8_t field = 0);
  void failParse(ParseError error, uint8_t field = 0);
  void failRange(uint8_t field);
  void putResult(Status status);
  void put(const char* text, uint8_t length);
  void putP(const char* text_P);
  void putKeyP(const char* key_P, const char* text_P) {
    putP(key_P);
    putP(text_P);
  }
  void putChar(char c);
  void putUint(uint32_t value);
  void putDecimal(int32_t value, uint8_t decimals);
  void putKeyUint(const char* key_P, uint32_t value);
  void putKeyDecimal(const char* key_P, int32_t value, uint8_t decimals);
  void putDir(int8_t direction);
  void putMove(Status status, uint8_t range_field);
  // Field checks: true when the field is acceptable; otherwise the line is answered.
  bool needFields(const Command& cmd, uint8_t n);
  bool decimalField(const Command& cmd, uint8_t i, uint8_t decimals, int32_t lo, int32_t hi,
                    int32_t& out);
  bool intField(const Command& cmd, uint8_t i, int32_t lo, int32_t hi, int32_t& out);
  bool channelField(const Command& cmd, uint8_t i, uint8_t& channel, uint8_t& index);
  const char* mappingName_P() const;
  const char* watchdogActionName_P() const;
  const char* calibrationSourceName_P() const;
  bool applyCalibration(const Calibration& calibration, uint32_t now_ms, uint8_t field);
  void doPose(const Command& cmd, uint32_t now_ms);
  bool readBend(const Command& cmd, uint8_t field, uint8_t segment, FixedPose& pose);
  void putBends(uint8_t first, uint8_t last);
  void putAngles(uint8_t index, uint32_t now_ms);
  void doServo(const Command& cmd, uint32_t now_ms, bool pulse);
  void doGripper(const Command& cmd, uint32_t now_ms);
  void doCal(const Command& cmd, uint32_t now_ms);
  void doCalStore(const Command& cmd, uint32_t now_ms, Calibration& calibration);
  void doCalOsc(const Command& cmd, uint32_t now_ms, Calibration& calibration);
  void doCalServo(const Command& cmd, uint32_t now_ms, Calibration& calibration);
  void doWatchdog(const Command& cmd, uint32_t now_ms);
  void doLimits(const Command& cmd);
  void doStatus(uint32_t now_ms);
  void doSetting(const Command& cmd);

  Controller& controller_;
  TextSink& out_;
  ByteStore* store_;
  uint16_t store_base_;
  LineAssembler assembler_;
  uint16_t expected_sequence_;
  bool sequence_started_;
  bool strict_;
  bool reply_has_sequence_;
  bool reply_has_checksum_;
  uint8_t reply_checksum_;
  uint16_t reply_sequence_;
  CalibrationStatus calibration_source_;
  uint8_t inflight_budget_;
};

}  // namespace endo

#endif  // ENDO_CORE_PROTOCOL_H
