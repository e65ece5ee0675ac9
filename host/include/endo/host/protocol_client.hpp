/**
 * @file protocol_client.hpp
 * @brief The host side of the firmware's line protocol (docs/protocol.md): replies matched
 * to the lines they answer, checksums and sequence numbers (strict mode), and the in-flight
 * byte budget the firmware states in its capability line.
 *
 * SerialPort (serial_port.hpp) moves bytes; this file knows what they mean. A ProtocolClient
 * sends lines and returns the firmware's replies, one per line, in order:
 *
 *     SerialPort port = SerialPort::open("/dev/ttyACM0");
 *     port.waitForBoot(300, 2500);
 *     ProtocolClient client(port, {.strict = true});
 *     client.call("speed 120");                       // throws DeviceError on "error: ..."
 *     const MoveReply move = client.pose({0, 30, 90, 20, 180, 10});
 *     client.waitForArrival();
 *     const ServoReading s0 = client.servo(0);
 *
 * Pipelining: submit() queues lines as long as the bytes in flight (sent, not yet answered)
 * stay within the firmware's budget (`inflight B` of the capability line; 0 or absent: one
 * line at a time), and nextReply() takes the replies in order. That is how a program streams
 * without ever overrunning the board's receive buffer.
 *
 * Strict mode frames every line as `#SEQ COMMAND*HH`, checks that every reply carries the same
 * number and a valid checksum, turns the firmware's own strict mode on for the session (so an
 * unframed or damaged line is refused there too) and puts it back as it was on close(). A line
 * the firmware found damaged (bad checksum, input lost, ...) is not executed and does not use
 * up its number: the client sends it again, with the same number, up to `resends` times. The
 * same happens when a line was lost (a later line's answer says `sequence: expected #SEQ`, or
 * nothing came back), or its answer was damaged: the link is left to go quiet, and every
 * unanswered line goes again in order. The numbers make that safe: a line the firmware had
 * already executed is refused as out of sequence and reported done (Reply::answer_lost).
 *
 * Failures and the exit codes of the `endo` tool (exitCodeFor): SerialError for the port (3
 * disconnected, 4 timeout or silence, 5 cannot open), DeviceError for the protocol (1: an
 * `error:` reply to call(), a corrupted or out-of-sequence reply, a move that stops).
 */
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "endo/host/serial_port.hpp"

namespace endo::host {

/// The robot answered `error: ...` to call(), a reply was corrupted or out of sequence, a move
/// did not finish, or the firmware does not match what the host expects.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Exit code of the `endo` tool for a port failure: 3 disconnected, 4 timeout, 5 cannot open.
int exitCodeFor(const SerialError& e);

/// Shortest decimal text of a value with at most `decimals` decimals ("90", "33.333", "-7.5"):
/// how the host writes numbers into protocol lines (the firmware keeps angles to 0.01 deg).
std::string formatNumber(double value, int decimals = 3);
/// Exit code for a protocol failure (1).
inline int exitCodeFor(const DeviceError&) { return 1; }

/// How a line read from the firmware relates to the command that was sent.
enum class ReplyLineKind {
  kOk,      ///< "ok" or "ok <data>": the command succeeded; ends the reply
  kError,   ///< "error" or "error: <reason>": the command was rejected; ends the reply
  kNotice,  ///< "info: ..." or "warning: ...": sent by the robot on its own, not a reply
  kOther    ///< anything else (data lines, banners): part of the reply, does not end it
};

/**
 * The reply-matching rule of the ENDO line protocol: every command line is answered by zero or
 * more other lines followed by exactly one final line, `ok[ data]` or `error: reason`
 * (docs/protocol.md: "ok #5 ...", "error: #5 reason" with sequence numbers, "*HH" checksums).
 * Lines starting with `info:` or `warning:` are the robot's own notices (boot banner, watchdog,
 * I2C trouble) and never part of a reply. Leading and trailing blanks are ignored; the words
 * are matched case-sensitively and must be whole words ("okay" and "errors" are not final
 * lines).
 */
ReplyLineKind classifyReplyLine(std::string_view line);

/// The firmware's answer to one command.
struct Reply {
  bool ok = false;                   ///< final line was ok
  std::string final_line;            ///< the ok/error line itself, as received
  std::vector<std::string> lines;    ///< data lines before the final one, in order
  std::vector<std::string> notices;  ///< info:/warning: lines that arrived meanwhile
  /// The final line's text after "ok" or "error:" without its "#SEQ" and "*HH" (trimmed).
  std::string data;
  /// The text after "error:" (trimmed), or "" for ok.
  std::string errorReason() const;
  /// Strict mode: the line was executed, but its answer was lost on the way (the line was sent
  /// again and the firmware refused it as already done), so `data` is unknown (empty).
  bool answer_lost = false;
};

/**
 * Sends one line as it is (no framing) and reads until its final line.
 * @param timeout_ms longest silence allowed between lines of the reply
 * @throws SerialError kSilent when nothing came back, kTimeout when the reply did not finish,
 *         kDisconnected when the device went away
 */
Reply transact(SerialPort& port, std::string_view line, int timeout_ms = 2000);

/// The protocol's "*HH" checksum of text: the XOR of its characters (the core's lineChecksum).
unsigned protocolChecksum(std::string_view text);

/// "text*HH".
std::string withChecksum(std::string_view text);

/// What the firmware's capability line (`version`, or `info:` at start-up) says.
struct Capabilities {
  std::string line;      ///< the text from "endo-fw" on
  std::string firmware;  ///< "1.2.0"
  int protocol = 0;
  int segments = 0;
  int servos = 0;
  int inflight_bytes = 0;  ///< the in-flight budget; 0: not stated (one line at a time)
  int queue = 0;           ///< moves the firmware queues behind the current one
  std::vector<std::string> options;
  /// True when the options name `option`.
  bool has(std::string_view option) const;
};

/**
 * Reads a capability line ("endo-fw 1.2.0 protocol 2 segments 3 ..."; an "ok " or "info: "
 * before it is skipped). Older firmware without the flow-control fields gives 0 for them.
 * @throws DeviceError when the text is no capability line
 */
Capabilities parseCapabilities(std::string_view text);

/// `ok move <ms> ms[ clamped <n>]`.
struct MoveReply {
  int move_ms = 0;
  int clamped = 0;
};

/// `servo CH`: present and target angle, pulse and ticks.
struct ServoReading {
  int channel = -1;
  double angle_deg = 0;   ///< present (interpolated) angle
  double target_deg = 0;  ///< target of the move
  double pulse_us = 0;
  int ticks = 0;  ///< PCA9685 on-time the firmware writes
};

/// `status`, every key=value of it, with the ones a program waits on parsed.
struct DeviceStatus {
  std::string state;  ///< relaxed, holding or moving
  double move_ms = 0;
  bool watchdog_tripped = false;
  std::map<std::string, std::string> fields;
};

/// The value of `key=` in a reply's data ("state=holding move_ms=0 ..."), or "" when absent.
std::string replyField(std::string_view data, std::string_view key);

/// How a ProtocolClient talks.
struct ClientOptions {
  int timeout_ms = 2000;  ///< longest silence while a reply is due
  bool strict = false;    ///< frame lines with #SEQ and *HH and check every reply
  /// In-flight budget in bytes; -1: the firmware's (capability line), 0: one line at a time.
  int inflight_bytes = -1;
  /// Strict: how often one line is sent again when it, or its answer, was damaged or lost.
  int resends = 3;
  /// Strict: after a damaged or lost line, how long the link must stay quiet before the
  /// unanswered lines go again (the answers to lines sent before are drained meanwhile).
  int quiet_ms = 50;
};

/// Counts of a session, for reports.
struct ClientStats {
  long lines = 0;    ///< lines answered
  long resends = 0;  ///< times a line was sent again (damaged, lost, or answer lost)
  long max_inflight_bytes = 0;
  long answers_lost = 0;   ///< lines executed whose answer never arrived intact
  long stale_answers = 0;  ///< answers to lines sent before a resend, skipped
};

/// The request/reply link to the firmware (see the file comment).
class ProtocolClient {
 public:
  /// Talks over an open port (boot output already taken, e.g. SerialPort::waitForBoot).
  explicit ProtocolClient(SerialPort& port, const ClientOptions& options = {});
  /// Puts the firmware's strict mode back (strict sessions); errors are ignored.
  ~ProtocolClient();
  ProtocolClient(const ProtocolClient&) = delete;
  ProtocolClient& operator=(const ProtocolClient&) = delete;

  /// The firmware's capability line, asked with `version` the first time.
  const Capabilities& capabilities();

  /**
   * Sends one line and returns its reply, ok or error; throws only for port failures and
   * for replies that cannot be trusted (DeviceError: corrupted, wrong number). Earlier
   * submitted lines are answered first (their replies stay for nextReply()).
   */
  Reply request(std::string_view command);
  /// request(), and a DeviceError naming context when the firmware answers `error:`.
  std::string call(std::string_view command, std::string_view context = {});

  /**
   * Queues a line: sends it as soon as the bytes in flight allow (waiting for earlier
   * replies meanwhile, kept for nextReply()). Lines are answered in the order submitted.
   */
  void submit(std::string_view command);
  /// The reply to the oldest submitted line not yet returned (waits for it).
  Reply nextReply();
  /// Lines submitted and not yet returned by nextReply().
  size_t pending() const { return sent_.size() + waiting_.size() + replies_.size(); }
  /// Every reply, in order, to lines streamed within the budget.
  std::vector<Reply> requestAll(const std::vector<std::string>& commands);

  /// `pose T1 T2 ...` (degrees, base segment first): the move's duration and clamp count.
  MoveReply pose(const std::vector<double>& theta_deg, std::string_view context = {});
  /// `servo CH`.
  ServoReading servo(int channel, std::string_view context = {});
  /// `status`.
  DeviceStatus status(std::string_view context = {});
  /**
   * Polls `status` until state=holding with move_ms=0; returns the polls. A move whose
   * remaining time stops going down for the timeout (wall time) is a DeviceError, and so is
   * a robot that relaxed.
   */
  int waitForArrival(std::string_view context = {});

  /// Puts the firmware's strict mode back as it was found (strict sessions).
  void close();

  const ClientStats& stats() const { return stats_; }
  const ClientOptions& options() const { return options_; }
  /// The line as it goes on the wire (framed in strict mode), for messages.
  const std::string& lastLine() const { return last_line_; }

 private:
  struct Pending {
    std::string command;  ///< as given
    std::string wire;     ///< as sent, without "\n"
    long seq = -1;        ///< -1: unframed
    int resends = 0;
    int timeouts = 0;
    long generation = 0;  ///< resyncs_ when it was sent
  };
  enum class Verdict { kDone, kStale, kResend };
  std::string frame(std::string_view command, long& seq);
  void startStrict();
  int budget() const;
  void learnBudget();
  void fill();
  void enqueue(std::string_view command);
  size_t inflightBytes() const;
  void sendPending(Pending p);
  Reply readOne();
  Reply readNext();
  Verdict settle(Pending& p, Reply& reply, std::string& why);
  void resync();

  SerialPort& port_;
  ClientOptions options_;
  ClientStats stats_;
  Capabilities caps_;
  bool have_caps_ = false;
  bool strict_started_ = false;
  std::string strict_before_;
  long next_seq_ = 0;
  long resyncs_ = 0;             ///< times the pipe was drained and its lines sent again
  std::deque<Pending> sent_;     ///< on the wire, unanswered
  std::deque<Pending> waiting_;  ///< submitted, not yet sent (budget)
  std::deque<Reply> replies_;    ///< answered, not yet taken
  std::vector<std::string> notices_;
  std::string last_line_;
};

}  // namespace endo::host
