/**
 * @file pca9685.hpp
 * @brief A model of the NXP PCA9685 16-channel PWM controller as seen from its I2C bus.
 *
 * Pure C++ (no simavr): the twin feeds it bus events (address, data, read, stop) and the
 * simulated time; tests drive it directly. What is modelled, from the datasheet (Rev. 4):
 * - the register file: MODE1, MODE2, SUBADR1-3, ALLCALLADR, LED0..15 ON/OFF, ALL_LED, PRE_SCALE
 *   and TestMode; reserved bits read 0; registers 0x46..0xF9 are not acknowledged;
 * - auto-increment (MODE1.AI): past LED15_OFF_H (0x45) and past PRE_SCALE (0xFE) the pointer
 *   rolls over to MODE1, as the register summary's remark says;
 * - SLEEP: the oscillator stops and the outputs go low; PRE_SCALE is writable only while
 *   asleep (a write when awake is ignored and counted) and never below 3;
 * - RESTART: set by the chip when it is put to sleep with PWM running; after waking the
 *   outputs stay off until 1 is written to RESTART (or a PWM register is written and STOPped);
 *   writing RESTART earlier than 500 us after SLEEP was cleared is counted as a violation;
 * - ALL_LED_ON/OFF write every channel and read back 0;
 * - output change on STOP (MODE2.OCH = 0) or per acknowledged byte (OCH = 1);
 * - addresses: its own 7-bit address, LED All Call (MODE1.ALLCALL, ALLCALLADR), SUBADR1-3 when
 *   enabled, and the general call software reset (0x00, data 0x06, STOP); nothing else is
 *   acknowledged.
 * Times are nanoseconds of simulated time since power-up.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

namespace endo::twin {

/// Register addresses and bits of the PCA9685.
namespace pca9685 {
constexpr uint8_t kMode1 = 0x00;
constexpr uint8_t kMode2 = 0x01;
constexpr uint8_t kSubAdr1 = 0x02;
constexpr uint8_t kSubAdr2 = 0x03;
constexpr uint8_t kSubAdr3 = 0x04;
constexpr uint8_t kAllCallAdr = 0x05;
constexpr uint8_t kLed0OnL = 0x06;  ///< LEDn_ON_L = 0x06 + 4 n, then ON_H, OFF_L, OFF_H
constexpr uint8_t kLastLedReg = 0x45;
constexpr uint8_t kAllLedOnL = 0xFA;
constexpr uint8_t kAllLedOnH = 0xFB;
constexpr uint8_t kAllLedOffL = 0xFC;
constexpr uint8_t kAllLedOffH = 0xFD;
constexpr uint8_t kPrescale = 0xFE;
constexpr uint8_t kTestMode = 0xFF;

constexpr uint8_t kRestart = 0x80;  ///< MODE1 bit 7
constexpr uint8_t kExtClk = 0x40;
constexpr uint8_t kAutoIncrement = 0x20;
constexpr uint8_t kSleep = 0x10;
constexpr uint8_t kSub1 = 0x08;
constexpr uint8_t kSub2 = 0x04;
constexpr uint8_t kSub3 = 0x02;
constexpr uint8_t kAllCall = 0x01;

constexpr uint8_t kInvert = 0x10;             ///< MODE2 bit 4
constexpr uint8_t kOutputChangeOnAck = 0x08;  ///< MODE2 bit 3 (OCH)
constexpr uint8_t kFullBit = 0x10;  ///< bit 4 of LEDn_ON_H / LEDn_OFF_H: full on / full off

constexpr int kChannels = 16;
constexpr size_t kLedRegisters = 64;  ///< 4 per channel, 0x06..0x45
constexpr uint8_t kMinPrescale = 3;
constexpr uint64_t kOscillatorStartup_ns = 500000;  ///< datasheet: 500 us after waking
constexpr uint8_t kSoftwareResetByte = 0x06;
}  // namespace pca9685

/// Static configuration of one modelled chip.
struct Pca9685Params {
  uint8_t address7 = 0x40;            ///< 7-bit address set by the A0-A5 pins
  uint32_t oscillator_hz = 25000000;  ///< internal oscillator (real chips: 23-27 MHz)
};

/// What a channel's pin does at a given moment.
struct PwmOutput {
  bool pulsing = false;        ///< a periodic pulse train (not constant high or low)
  bool constant_high = false;  ///< only meaningful when !pulsing
  double high_us = 0;          ///< high time per frame (when pulsing)
  double period_us = 0;        ///< frame period (0 while the oscillator is stopped)
};

/// Things the firmware did that a datasheet forbids or that had no effect; tests assert on them.
struct Pca9685Counters {
  uint32_t prescale_writes_ignored = 0;  ///< PRE_SCALE written while awake
  uint32_t restart_too_early = 0;        ///< RESTART written < 500 us after waking
  uint32_t software_resets = 0;          ///< general call SWRST executed
  uint32_t nacked_bytes = 0;             ///< bytes addressed to us that we did not acknowledge
  uint32_t transactions = 0;             ///< addressed transactions ended by STOP
  uint32_t test_mode_writes = 0;         ///< writes to the reserved TestMode register
};

/// One register write as the chip received it (the byte on the bus, before reserved bits
/// are masked), numbered from the model's creation.
struct RegisterWrite {
  uint64_t index = 0;  ///< 0 for the model's first write
  uint8_t reg = 0;
  uint8_t value = 0;
};

/// The modelled chip. Not thread-safe; one instance per simulated board.
class Pca9685 {
 public:
  /// Creates the chip in its power-up state.
  explicit Pca9685(const Pca9685Params& params = {});

  /// Returns every register and internal state to the power-up values.
  void powerOnReset();

  // ---- bus side -------------------------------------------------------------------------
  /**
   * A START (or repeated START) followed by an address byte.
   * @param address_rw 8-bit address byte: 7-bit address << 1 | R/W
   * @return true when the chip acknowledges (it is addressed)
   */
  bool onAddress(uint8_t address_rw, uint64_t now_ns);
  /// A data byte written by the master; returns the chip's ACK.
  bool onWrite(uint8_t data, uint64_t now_ns);
  /// A data byte read by the master: the chip's answer (0xFF when not addressed: bus idles high).
  uint8_t onRead(uint64_t now_ns);
  /// A STOP condition: ends the transaction, latches outputs (OCH = 0), runs a pending SWRST.
  void onStop(uint64_t now_ns);

  // ---- inspection (no side effects) -----------------------------------------------------
  /// The register as a bus read would return it (ALL_LED read 0; reserved registers 0).
  uint8_t reg(uint8_t address) const;
  /// Output-latched LEDn_ON count (12 bits plus the full-on bit 12) of channel ch.
  uint16_t onCount(int ch) const;
  /// Output-latched LEDn_OFF count (12 bits plus the full-off bit 12) of channel ch.
  uint16_t offCount(int ch) const;
  /// True while MODE1.SLEEP is set.
  bool sleeping() const { return (regs_[pca9685::kMode1] & pca9685::kSleep) != 0; }
  /// True when the PWM outputs run: awake, oscillator stable, not waiting for RESTART.
  bool outputsRunning(uint64_t now_ns) const;
  /// PWM frame rate from PRE_SCALE and the oscillator: osc / (4096 (prescale + 1)).
  double frameRate_hz() const;
  /// One PWM frame, microseconds.
  double framePeriod_us() const { return 1e6 / frameRate_hz(); }
  /// The pin's behaviour at now_ns (from the output latch, MODE2.INVRT and sleep state).
  PwmOutput output(int ch, uint64_t now_ns) const;
  /// Counters of ignored or forbidden operations.
  const Pca9685Counters& counters() const { return counters_; }
  /// The chip's configuration.
  const Pca9685Params& params() const { return params_; }
  /// True while a transaction addressed to this chip is open (between address and STOP).
  bool addressed() const { return mode_ != Mode::kIdle; }
  /// Register writes received since the model was created (invalid addresses included).
  uint64_t writeCount() const { return write_count_; }
  /**
   * The register writes from index first on, oldest first: the last kWriteLogSize writes are
   * kept, so a test can replay what a sketch wrote between two points of its run.
   */
  std::vector<RegisterWrite> writesSince(uint64_t first) const;
  static constexpr size_t kWriteLogSize = 4096;

 private:
  enum class Mode { kIdle, kGeneralCall, kPointer, kWriteData, kRead };
  void writeRegister(uint8_t address, uint8_t value, uint64_t now_ns);
  void writeMode1(uint8_t value, uint64_t now_ns);
  void advancePointer();
  void latchOutputs();
  bool anyChannelActive() const;
  static bool validRegister(uint8_t address);
  /// Index of byte (0 ON_L .. 3 OFF_H) of channel ch in latched_ (add kLed0OnL for regs_).
  static size_t led(int ch, int byte) {
    return static_cast<size_t>(ch) * 4 + static_cast<size_t>(byte);
  }

  Pca9685Params params_;
  std::array<uint8_t, 256> regs_{};
  std::array<uint8_t, pca9685::kLedRegisters> latched_{};  ///< LED registers the pins follow
  Mode mode_ = Mode::kIdle;
  uint8_t pointer_ = 0;
  bool led_written_ = false;   ///< a PWM register was written in this transaction
  bool swrst_armed_ = false;   ///< general call received 0x06: reset at STOP
  bool restart_hold_ = false;  ///< woke with RESTART set: outputs off until restarted
  uint64_t wake_ns_ = 0;       ///< when SLEEP was last cleared
  Pca9685Counters counters_;
  std::deque<RegisterWrite> write_log_;
  uint64_t write_count_ = 0;
};

}  // namespace endo::twin
