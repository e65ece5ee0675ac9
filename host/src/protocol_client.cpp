// The host side of the firmware's line protocol: framing, reply matching, flow control.
#include "endo/host/protocol_client.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "endo/core/command_parser.h"

namespace endo::host {

namespace {

constexpr long kMaxSequence = 65535;  // protocol: #0..#65535, #0 restarts the count

std::string_view trim(std::string_view s) {
  const size_t first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

/// Concatenates message parts in one string.
template <typename... Parts>
std::string cat(const Parts&... parts) {
  std::string out;
  ((out += parts), ...);
  return out;
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// A reply's final line taken apart: checksum checked, "#SEQ" read, the rest as data.
struct FinalLine {
  bool has_checksum = false;
  bool checksum_ok = true;
  long tag = -1;  ///< the "#SEQ" it carries, or -1
  std::string data;
};

FinalLine dissect(std::string_view line, bool ok) {
  FinalLine f;
  std::string_view body = trim(line);
  const size_t star = body.rfind('*');
  if (star != std::string_view::npos && star + 3 == body.size() && hexValue(body[star + 1]) >= 0 &&
      hexValue(body[star + 2]) >= 0) {
    f.has_checksum = true;
    const unsigned given =
        static_cast<unsigned>(hexValue(body[star + 1]) * 16 + hexValue(body[star + 2]));
    f.checksum_ok = protocolChecksum(body.substr(0, star)) == given;
    body = body.substr(0, star);
  }
  body.remove_prefix(std::min<size_t>(ok ? 2 : 5, body.size()));  // "ok" / "error"
  if (!ok && !body.empty() && body.front() == ':') body.remove_prefix(1);
  body = trim(body);
  if (!body.empty() && body.front() == '#') {
    size_t n = 1;
    long seq = 0;
    while (n < body.size() && body[n] >= '0' && body[n] <= '9' && n < 7) {
      seq = seq * 10 + (body[n] - '0');
      ++n;
    }
    if (n > 1 && (n == body.size() || body[n] == ' ')) {
      f.tag = seq;
      body = trim(body.substr(n));
    }
  }
  f.data = std::string(body);
  return f;
}

/// A number after `key` (space separated: "segments 3") in a capability line; 0 when absent.
int wordValue(std::string_view text, std::string_view key) {
  const std::string padded = cat(" ", std::string(text), " ");
  const std::string needle = cat(" ", std::string(key), " ");
  const size_t at = padded.find(needle);
  if (at == std::string::npos) return 0;
  return std::atoi(padded.c_str() + at + needle.size());
}

double numberField(std::string_view data, std::string_view key, std::string_view what) {
  const std::string text = replyField(data, key);
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || !std::isfinite(value)) {
    throw DeviceError(cat(std::string(what), ": reply has no number ", std::string(key), "= (\"",
                          std::string(data), "\")"));
  }
  return value;
}

std::string contextOr(std::string_view context, std::string_view command) {
  return context.empty() ? cat("`", std::string(command), "`") : std::string(context);
}

}  // namespace

// Shortest decimal text of a value with at most 3 decimals ("90", "33.333", "-7.5").
std::string formatNumber(double value, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 6), value);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

int exitCodeFor(const SerialError& e) {
  switch (e.kind()) {
    case SerialError::Kind::kOpen:
      return 5;
    case SerialError::Kind::kDisconnected:
    case SerialError::Kind::kIo:
      return 3;
    case SerialError::Kind::kTimeout:
    case SerialError::Kind::kSilent:
      return 4;
  }
  return 1;
}

ReplyLineKind classifyReplyLine(std::string_view line) {
  const std::string_view s = trim(line);
  auto word = [&](std::string_view w) {
    return s.size() >= w.size() && s.compare(0, w.size(), w) == 0 &&
           (s.size() == w.size() || s[w.size()] == ' ' || s[w.size()] == ':' ||
            s[w.size()] == '\t');
  };
  if (word("ok")) return ReplyLineKind::kOk;
  if (word("error")) return ReplyLineKind::kError;
  if (s.rfind("info:", 0) == 0 || s.rfind("warning:", 0) == 0) return ReplyLineKind::kNotice;
  return ReplyLineKind::kOther;
}

std::string Reply::errorReason() const { return ok ? "" : dissect(final_line, false).data; }

Reply transact(SerialPort& port, std::string_view line, int timeout_ms) {
  port.writeLine(line, timeout_ms);
  Reply reply;
  for (;;) {
    std::optional<std::string> got = port.readLine(timeout_ms);
    if (!got) {
      const bool silent = reply.lines.empty() && !port.hasPartialLine();
      throw SerialError(silent ? SerialError::Kind::kSilent : SerialError::Kind::kTimeout,
                        cat(port.path(), ": no ", silent ? "reply" : "end of reply", " to '",
                            std::string(line), "' within ", std::to_string(timeout_ms), " ms"));
    }
    const ReplyLineKind kind = classifyReplyLine(*got);
    if (kind == ReplyLineKind::kNotice) {
      reply.notices.push_back(std::move(*got));
      continue;
    }
    if (kind == ReplyLineKind::kOther) {
      reply.lines.push_back(std::move(*got));
      continue;
    }
    reply.ok = kind == ReplyLineKind::kOk;
    reply.final_line = std::move(*got);
    reply.data = dissect(reply.final_line, reply.ok).data;
    return reply;
  }
}

unsigned protocolChecksum(std::string_view text) {
  // The core's lineChecksum takes up to 255 characters at a time; XOR composes.
  unsigned x = 0;
  while (!text.empty()) {
    const size_t n = std::min<size_t>(text.size(), 255);
    x ^= endo::lineChecksum(text.data(), static_cast<uint8_t>(n));
    text.remove_prefix(n);
  }
  return x;
}

std::string withChecksum(std::string_view text) {
  char star[8];
  std::snprintf(star, sizeof star, "*%02X", protocolChecksum(text));
  return cat(std::string(text), star);
}

bool Capabilities::has(std::string_view option) const {
  return std::find(options.begin(), options.end(), option) != options.end();
}

Capabilities parseCapabilities(std::string_view text) {
  std::string_view s = trim(text.substr(0, text.find_first_of("\r\n")));
  for (std::string_view prefix : {"ok", "info:"}) {
    if (s.rfind(prefix, 0) == 0) s = trim(s.substr(prefix.size()));
  }
  if (s.rfind("endo-fw ", 0) != 0) {
    throw DeviceError(cat("not a capability line: `", std::string(text), "`"));
  }
  Capabilities c;
  c.line = std::string(s);
  const size_t end = s.find(' ', 8);
  c.firmware = std::string(s.substr(8, end == std::string_view::npos ? end : end - 8));
  c.protocol = wordValue(s, "protocol");
  c.segments = wordValue(s, "segments");
  c.servos = wordValue(s, "servos");
  c.inflight_bytes = wordValue(s, "inflight");
  c.queue = wordValue(s, "queue");
  const std::string padded = cat(" ", c.line, " ");
  const size_t at = padded.find(" options ");
  if (at != std::string::npos) {
    const size_t from = at + 9;
    const std::string list = padded.substr(from, padded.find(' ', from) - from);
    size_t p = 0;
    while (p <= list.size()) {
      const size_t comma = std::min(list.find(',', p), list.size());
      if (comma > p) c.options.push_back(list.substr(p, comma - p));
      p = comma + 1;
    }
  }
  return c;
}

std::string replyField(std::string_view data, std::string_view key) {
  const std::string needle = cat(std::string(key), "=");
  size_t pos = 0;
  while ((pos = data.find(needle, pos)) != std::string_view::npos) {
    if (pos == 0 || data[pos - 1] == ' ') {
      const size_t start = pos + needle.size();
      const size_t end = data.find(' ', start);
      return std::string(
          data.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    }
    pos += needle.size();
  }
  return "";
}

// --- ProtocolClient ------------------------------------------------------------------------

ProtocolClient::ProtocolClient(SerialPort& port, const ClientOptions& options)
    : port_(port), options_(options) {}

ProtocolClient::~ProtocolClient() {
  try {
    close();
  } catch (const std::exception&) {
    // The port may be gone; the first error is what the caller reports.
  }
}

std::string ProtocolClient::frame(std::string_view command, long& seq) {
  if (!options_.strict) {
    seq = -1;
    return std::string(command);
  }
  if (next_seq_ > kMaxSequence) next_seq_ = 0;  // #0 restarts the firmware's count
  seq = next_seq_++;
  return withChecksum(cat("#", std::to_string(seq), " ", std::string(command)));
}

const Capabilities& ProtocolClient::capabilities() {
  if (!have_caps_) {
    // Asked on an empty pipeline, one line at a time (the budget is not known yet).
    have_caps_ = true;  // before the request: the request itself must not ask again
    try {
      const Reply r = request("version");
      if (!r.ok) throw DeviceError(cat("`version` answered `", r.final_line, "`"));
      caps_ = parseCapabilities(r.data);
    } catch (...) {
      have_caps_ = false;
      throw;
    }
  }
  return caps_;
}

void ProtocolClient::startStrict() {
  if (!options_.strict || strict_started_) return;
  strict_started_ = true;
  strict_before_ = call("strict", "strict mode");
  if (strict_before_ != "on") call("strict on", "strict mode");
}

void ProtocolClient::close() {
  if (!strict_started_) return;
  strict_started_ = false;
  while (pending() > 0) nextReply();
  if (strict_before_ == "off") {
    // Unframed after this: "strict off" must itself be framed while strict is on.
    call("strict off", "strict mode");
  }
}

int ProtocolClient::budget() const {
  if (options_.inflight_bytes >= 0) return options_.inflight_bytes;
  return have_caps_ ? caps_.inflight_bytes : 0;  // unknown: one line at a time
}

void ProtocolClient::learnBudget() {
  if (options_.inflight_bytes >= 0 || have_caps_) return;
  while (!sent_.empty() || !waiting_.empty()) replies_.push_back(readNext());
  try {
    capabilities();
  } catch (const DeviceError&) {
    // No capability line (another sketch, older firmware): one line at a time.
    caps_ = Capabilities();
    have_caps_ = true;
  }
}

void ProtocolClient::fill() {
  while (!waiting_.empty() &&
         (sent_.empty() || inflightBytes() + waiting_.front().wire.size() + 1 <=
                               static_cast<size_t>(std::max(budget(), 0)))) {
    Pending next = std::move(waiting_.front());
    waiting_.pop_front();
    sendPending(std::move(next));
  }
}

size_t ProtocolClient::inflightBytes() const {
  size_t n = 0;
  for (const Pending& p : sent_) n += p.wire.size() + 1;
  return n;
}

void ProtocolClient::sendPending(Pending p) {
  p.generation = resyncs_;
  port_.writeLine(p.wire, options_.timeout_ms);
  last_line_ = p.wire;
  sent_.push_back(std::move(p));
  stats_.max_inflight_bytes =
      std::max(stats_.max_inflight_bytes, static_cast<long>(inflightBytes()));
}

void ProtocolClient::submit(std::string_view command) {
  learnBudget();  // a program that pipelines needs the firmware's budget first
  enqueue(command);
}

void ProtocolClient::enqueue(std::string_view command) {
  if (command.find_first_of("\r\n") != std::string_view::npos) {
    throw DeviceError(cat("`", std::string(command), "`: one line at a time"));
  }
  startStrict();  // before the first line of the caller's
  Pending p;
  p.command = std::string(command);
  p.wire = frame(command, p.seq);
  if (p.wire.size() > kMaxLineLength) {
    throw DeviceError(cat("`", p.wire, "` is longer than the protocol's ",
                          std::to_string(kMaxLineLength), " characters"));
  }
  waiting_.push_back(std::move(p));
  fill();  // what the budget allows now; the rest goes as replies come back (nextReply)
}

Reply ProtocolClient::readOne() {
  Reply reply;
  const std::string& line = sent_.front().wire;
  for (;;) {
    std::optional<std::string> got = port_.readLine(options_.timeout_ms);
    if (!got) {
      const bool silent = reply.lines.empty() && !port_.hasPartialLine();
      throw SerialError(silent ? SerialError::Kind::kSilent : SerialError::Kind::kTimeout,
                        cat(port_.path(), ": no ", silent ? "reply" : "end of reply", " to '", line,
                            "' within ", std::to_string(options_.timeout_ms), " ms"));
    }
    const ReplyLineKind kind = classifyReplyLine(*got);
    if (kind == ReplyLineKind::kNotice) {
      reply.notices.push_back(std::move(*got));
      continue;
    }
    if (kind == ReplyLineKind::kOther) {
      reply.lines.push_back(std::move(*got));
      continue;
    }
    reply.ok = kind == ReplyLineKind::kOk;
    reply.final_line = std::move(*got);
    return reply;
  }
}

namespace {

/// How far `tag` is behind `seq` in the protocol's 16-bit count (0: the same number).
long behind(long seq, long tag) {
  return ((seq - tag) % (kMaxSequence + 1) + (kMaxSequence + 1)) % (kMaxSequence + 1);
}

/// "sequence: expected #N": N, or -1 for any other text.
long expectedSequence(std::string_view data) {
  constexpr std::string_view kPrefix = "sequence: expected #";
  if (data.substr(0, kPrefix.size()) != kPrefix) return -1;
  const std::string digits(data.substr(kPrefix.size()));
  char* end = nullptr;
  const long n = std::strtol(digits.c_str(), &end, 10);
  return end != digits.c_str() && *end == '\0' && n >= 0 && n <= kMaxSequence ? n : -1;
}

}  // namespace

// What a reply means for the line at the front of the pipe. Unframed lines take the reply as
// it is. Framed lines use the numbers (docs/protocol.md, "Checksums and sequence numbers"): a
// line that was damaged, lost, or answered by a damaged reply is sent again with the same
// number, and the firmware's count makes that safe: a line it had already executed is refused
// as out of sequence (`expected #SEQ+1`) and is then known to be done.
ProtocolClient::Verdict ProtocolClient::settle(Pending& p, Reply& reply, std::string& why) {
  const FinalLine f = dissect(reply.final_line, reply.ok);
  reply.data = f.data;
  if (p.seq < 0) {
    if (f.has_checksum && !f.checksum_ok) {
      throw DeviceError(cat("answer `", reply.final_line, "` to `", p.wire,
                            "` has a bad checksum (corrupted line)"));
    }
    return Verdict::kDone;
  }
  if (f.has_checksum && !f.checksum_ok) {
    why = cat("answer `", reply.final_line, "` has a bad checksum (corrupted line)");
    return Verdict::kResend;
  }
  if (!f.has_checksum || (f.tag < 0 && reply.ok)) {
    why = cat("answer `", reply.final_line, "` has no ", f.has_checksum ? "#SEQ" : "checksum");
    return Verdict::kResend;
  }
  if (f.tag < 0) {
    // Untagged: the firmware found a line damaged (bad checksum, input lost, ...), p or a
    // fragment of it split off by a corrupted terminator, or got a fragment without a number.
    why = cat("the firmware found `", p.wire, "` damaged: ", f.data);
    return Verdict::kResend;
  }
  const long expected = reply.ok ? -1 : expectedSequence(f.data);
  if (f.tag == p.seq) {
    const long ahead = expected < 0 ? 0 : behind(expected, p.seq);
    if (ahead > 0 && ahead < (kMaxSequence + 1) / 2) {
      // Sent again, but the firmware had executed it (and maybe the lines after it): its
      // answer was lost on the way.
      reply.ok = true;
      reply.answer_lost = true;
      reply.data.clear();
      ++stats_.answers_lost;
    }
    return Verdict::kDone;
  }
  const long lag = behind(p.seq, f.tag);
  if (lag > 0 && lag < (kMaxSequence + 1) / 2) return Verdict::kStale;  // an earlier line's
  // A later line's answer. "expected #p.seq" means the firmware never got p: lost on the way.
  for (const Pending& later : sent_) {
    if (later.seq == f.tag && later.generation == resyncs_) {
      why = expected == p.seq
                ? cat("`", p.wire, "` was lost on the way")
                : cat("answer `", reply.final_line, "` came before the answer to `", p.wire, "`");
      return Verdict::kResend;
    }
  }
  return Verdict::kStale;  // refused before the last resend: nothing was executed
}

void ProtocolClient::resync() {
  ++resyncs_;
  // Every answer still on its way is to a line sent before this point: the firmware refused
  // those after the damaged one (out of sequence) and executed none of them. Let them drain,
  // then send every unanswered line again, in order, with its own number.
  while (std::optional<std::string> line = port_.readLine(options_.quiet_ms)) {
    if (classifyReplyLine(*line) == ReplyLineKind::kNotice) notices_.push_back(std::move(*line));
  }
  for (auto it = sent_.rbegin(); it != sent_.rend(); ++it) waiting_.push_front(std::move(*it));
  sent_.clear();
}

Reply ProtocolClient::nextReply() {
  if (!replies_.empty()) {
    Reply r = std::move(replies_.front());
    replies_.pop_front();
    return r;
  }
  return readNext();
}

Reply ProtocolClient::readNext() {
  if (sent_.empty() && waiting_.empty()) {
    throw DeviceError("a reply awaited without a line submitted");
  }
  for (;;) {
    if (sent_.empty()) {  // only after a resync emptied the pipe
      Pending next = std::move(waiting_.front());
      waiting_.pop_front();
      sendPending(std::move(next));
    }
    Reply reply;
    try {
      reply = readOne();
    } catch (const SerialError& e) {
      Pending& p = sent_.front();
      const bool silence =
          e.kind() == SerialError::Kind::kTimeout || e.kind() == SerialError::Kind::kSilent;
      // Framed lines: the line or its answer may have been lost; one more try says which.
      if (!silence || p.seq < 0 || p.timeouts >= 1) throw;
      ++p.timeouts;
      ++stats_.resends;
      resync();
      continue;
    }
    reply.notices.insert(reply.notices.begin(), notices_.begin(), notices_.end());
    notices_.clear();
    std::string why;
    const Verdict verdict = settle(sent_.front(), reply, why);
    if (verdict == Verdict::kStale) {
      notices_ = std::move(reply.notices);
      ++stats_.stale_answers;
      continue;
    }
    if (verdict == Verdict::kResend) {
      Pending& p = sent_.front();
      if (p.resends >= options_.resends) {
        throw DeviceError(cat(why, " (sent ", std::to_string(p.resends + 1), " times)"));
      }
      ++p.resends;
      ++stats_.resends;
      notices_ = std::move(reply.notices);
      resync();
      continue;
    }
    sent_.pop_front();
    ++stats_.lines;
    fill();  // refill the pipe within the budget before handing the reply back
    return reply;
  }
}

Reply ProtocolClient::request(std::string_view command) {
  while (!sent_.empty() || !waiting_.empty()) replies_.push_back(readNext());
  enqueue(command);  // alone on the wire: no budget needed
  return readNext();
}

std::vector<Reply> ProtocolClient::requestAll(const std::vector<std::string>& commands) {
  std::vector<Reply> out;
  out.reserve(commands.size());
  for (const std::string& c : commands) {
    submit(c);
    // Keep the pipe full but take replies as they come, so none waits in the port.
    while (!replies_.empty() || !waiting_.empty()) out.push_back(nextReply());
  }
  while (pending() > 0) out.push_back(nextReply());
  return out;
}

std::string ProtocolClient::call(std::string_view command, std::string_view context) {
  const Reply r = request(command);
  for (const std::string& notice : r.notices) {
    // The command was applied but the PCA9685 did not take it: the motion did not happen.
    if (notice.find("i2c error") != std::string::npos) {
      throw DeviceError(cat(contextOr(context, command), ": the robot reports `", notice, "`"));
    }
  }
  if (!r.ok) {
    throw DeviceError(cat(contextOr(context, command), ": `", std::string(command),
                          "` answered error: ", r.data));
  }
  return r.data;
}

MoveReply ProtocolClient::pose(const std::vector<double>& theta_deg, std::string_view context) {
  std::string command = "pose";
  for (double v : theta_deg) command.append(" ").append(formatNumber(v));
  const std::string moved = call(command, context);
  MoveReply m;
  if (std::sscanf(moved.c_str(), "move %d ms", &m.move_ms) != 1) {
    throw DeviceError(
        cat(contextOr(context, command), ": unexpected answer to `", command, "`: `", moved, "`"));
  }
  const size_t clamped = moved.find("clamped ");
  if (clamped != std::string::npos) m.clamped = std::atoi(moved.c_str() + clamped + 8);
  return m;
}

ServoReading ProtocolClient::servo(int channel, std::string_view context) {
  const std::string command = "servo " + std::to_string(channel);
  const std::string what = contextOr(context, command);
  const std::string data = call(command, what);
  ServoReading s;
  s.channel = channel;
  s.angle_deg = numberField(data, "angle", what);
  s.target_deg = numberField(data, "target", what);
  s.pulse_us = numberField(data, "pulse", what);
  s.ticks = static_cast<int>(numberField(data, "ticks", what));
  return s;
}

DeviceStatus ProtocolClient::status(std::string_view context) {
  const std::string data = call("status", context);
  DeviceStatus st;
  size_t p = 0;
  while (p < data.size()) {
    const size_t end = std::min(data.find(' ', p), data.size());
    const std::string item = data.substr(p, end - p);
    const size_t eq = item.find('=');
    if (eq != std::string::npos) {
      st.fields[item.substr(0, eq)] = item.substr(eq + 1);
    } else if (item == "tripped") {
      st.watchdog_tripped = true;
    }
    p = end + 1;
  }
  st.state = replyField(data, "state");
  st.move_ms = numberField(data, "move_ms", contextOr(context, "status"));
  return st;
}

int ProtocolClient::waitForArrival(std::string_view context) {
  using Clock = std::chrono::steady_clock;
  const std::string what = contextOr(context, "waiting for arrival");
  auto last_progress = Clock::now();
  double last_remaining = std::numeric_limits<double>::infinity();
  int polls = 0;
  for (;;) {
    const DeviceStatus st = status(what);
    ++polls;
    if (st.state == "holding" && st.move_ms == 0) return polls;
    if (st.state == "relaxed") throw DeviceError(cat(what, ": the robot relaxed during the move"));
    if (st.state != "moving" && st.state != "holding") {
      throw DeviceError(cat(what, ": unexpected state `", st.state, "`"));
    }
    // On the twin simulated time runs faster than wall time, on the robot at the same rate:
    // either way the time left must go down.
    const auto now = Clock::now();
    if (st.move_ms < last_remaining) {
      last_remaining = st.move_ms;
      last_progress = now;
    } else if (std::chrono::duration<double, std::milli>(now - last_progress).count() >
               options_.timeout_ms) {
      throw DeviceError(cat(what,
                            ": the move stopped progressing (move_ms=", formatNumber(st.move_ms),
                            " for more than ", std::to_string(options_.timeout_ms), " ms)"));
    }
  }
}

}  // namespace endo::host
