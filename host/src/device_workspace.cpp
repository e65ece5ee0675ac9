// The paper's exploration through the robot: pose, wait for arrival, read the servos back.
#include "endo/host/device_workspace.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>

namespace endo::host {

namespace {

constexpr double kDegPerRad = 57.29577951308232;
constexpr long kMaxSequence = 65535;  // protocol: #0..#65535, #0 restarts the count

std::string trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

/// Concatenates message parts in one string (no temporaries per `+`).
template <typename... Parts>
std::string cat(const Parts&... parts) {
  std::string out;
  ((out += parts), ...);
  return out;
}

/// Shortest decimal text of a value with at most 3 decimals ("90", "33.333", "-7.5").
std::string formatNumber(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", value);
  std::string s = buf;
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

/// The value of `key=` in a reply's data ("state=holding move_ms=0 ..."), or "" when absent.
std::string field(const std::string& data, const std::string& key) {
  const std::string needle = key + "=";
  size_t pos = 0;
  while ((pos = data.find(needle, pos)) != std::string::npos) {
    if (pos == 0 || data[pos - 1] == ' ') {
      const size_t start = pos + needle.size();
      const size_t end = data.find(' ', start);
      return data.substr(start, end == std::string::npos ? std::string::npos : end - start);
    }
    pos += needle.size();
  }
  return "";
}

double numberField(const std::string& data, const std::string& key, const std::string& what) {
  const std::string text = field(data, key);
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || !std::isfinite(value)) {
    throw DeviceError(cat(what, ": reply has no number ", key, "= (\"", data, "\")"));
  }
  return value;
}

/// A numbered, checksummed conversation with the firmware: every line `#SEQ COMMAND*HH`,
/// every answer checked for the same number and a valid checksum.
class Link {
 public:
  Link(SerialPort& port, int timeout_ms) : port_(port), timeout_ms_(timeout_ms) {}

  /// Sends a command; returns the answer's data (after "ok #SEQ"), throws on `error:`.
  std::string request(const std::string& command, const std::string& context) {
    if (next_seq_ > kMaxSequence) next_seq_ = 0;  // #0 restarts the firmware's count
    const long seq = next_seq_++;
    std::string line = "#" + std::to_string(seq) + " " + command;
    char star[8];
    std::snprintf(star, sizeof star, "*%02X", protocolChecksum(line));
    line += star;
    if (line.size() > 80) {
      throw DeviceError(
          cat(context, ": `", command, "` is longer than the protocol's 80 characters"));
    }
    const Reply reply = transact(port_, line, timeout_ms_);
    ++lines_;
    for (const std::string& notice : reply.notices) {
      std::fprintf(stderr, "device: %s\n", notice.c_str());
      // The command was applied but the PCA9685 did not take it: the motion did not happen.
      if (notice.find("i2c error") != std::string::npos) {
        throw DeviceError(cat(context, ": the robot reports `", notice, "`"));
      }
    }
    const std::string final_line = trimmed(reply.final_line);
    const std::string body = checkedBody(final_line, line, context);
    const std::string tag = "#" + std::to_string(seq);
    if (!reply.ok) {
      // "error: #SEQ reason"
      std::string reason = trimmed(
          body.substr(body.find(':') == std::string::npos ? body.size() : body.find(':') + 1));
      if (reason.compare(0, tag.size() + 1, tag + " ") == 0) reason = reason.substr(tag.size() + 1);
      throw DeviceError(cat(context, ": `", command, "` answered error: ", reason));
    }
    // "ok #SEQ[ data]"
    std::string rest = trimmed(body.substr(2));
    if (rest.compare(0, tag.size(), tag) != 0 ||
        (rest.size() > tag.size() && rest[tag.size()] != ' ')) {
      throw DeviceError(cat(context, ": answer `", final_line, "` to `", line, "` does not carry ",
                            tag, " (a line was lost or answered twice)"));
    }
    return trimmed(rest.substr(tag.size()));
  }

  long lines() const { return lines_; }

 private:
  /// Verifies "*HH" and returns the text before it.
  static std::string checkedBody(const std::string& final_line, const std::string& sent,
                                 const std::string& context) {
    const size_t star = final_line.rfind('*');
    if (star == std::string::npos || star + 3 != final_line.size()) {
      // An error reply to a line the firmware could not trust may come without a checksum;
      // it is still an error, reported as such.
      if (final_line.rfind("error", 0) == 0) return final_line;
      throw DeviceError(
          cat(context, ": answer `", final_line, "` to `", sent, "` has no checksum"));
    }
    const unsigned expected = std::strtoul(final_line.substr(star + 1).c_str(), nullptr, 16);
    std::string body = final_line.substr(0, star);
    if (protocolChecksum(body) != expected) {
      throw DeviceError(cat(context, ": answer `", final_line, "` to `", sent,
                            "` has a bad checksum (corrupted line)"));
    }
    return body;
  }

  SerialPort& port_;
  int timeout_ms_;
  long next_seq_ = 0;
  long lines_ = 0;
};

/// Polls `status` until the move is over: state=holding with move_ms=0. A move whose remaining
/// time stops going down for timeout_ms of wall time is an error (on the twin simulated time
/// runs faster than wall time, on the robot at the same rate: either way it must go down).
int waitForArrival(Link& link, int timeout_ms, const std::string& context) {
  using Clock = std::chrono::steady_clock;
  auto last_progress = Clock::now();
  double last_remaining = std::numeric_limits<double>::infinity();
  int polls = 0;
  for (;;) {
    const std::string status = link.request("status", context);
    ++polls;
    const std::string state = field(status, "state");
    const double remaining = numberField(status, "move_ms", context);
    if (state == "holding" && remaining == 0) return polls;
    if (state == "relaxed") {
      throw DeviceError(cat(context, ": the robot relaxed during the move (`", status, "`)"));
    }
    if (state != "moving" && state != "holding") {
      throw DeviceError(cat(context, ": unexpected status `", status, "`"));
    }
    const auto now = Clock::now();
    if (remaining < last_remaining) {
      last_remaining = remaining;
      last_progress = now;
    } else if (std::chrono::duration<double, std::milli>(now - last_progress).count() >
               timeout_ms) {
      throw DeviceError(cat(context,
                            ": the move stopped progressing (move_ms=", formatNumber(remaining),
                            " for more than ", std::to_string(timeout_ms), " ms)"));
    }
  }
}

/// The device settings the run changes, read before and written back after.
struct SavedSettings {
  std::string strict, mapping, speed, duration;
};

void restore(Link& link, const SavedSettings& saved) {
  link.request("mapping " + saved.mapping, "restoring settings");
  link.request("speed " + saved.speed, "restoring settings");
  link.request("duration " + saved.duration, "restoring settings");
  link.request("strict " + saved.strict, "restoring settings");
}

}  // namespace

unsigned protocolChecksum(const std::string& text) {
  unsigned sum = 0;
  for (const char c : text) sum ^= static_cast<unsigned char>(c);
  return sum & 0xFFu;
}

std::vector<DeviceMotion> runDeviceWorkspace(const RobotDescription& robot,
                                             const ExplorationOptions& options,
                                             const DeviceWorkspaceOptions& device,
                                             DeviceRunStats* stats,
                                             const DeviceProgress& progress) {
  if (options.model != ShapeModel::kConstantCurvature) {
    throw DeviceError(
        "the device run predicts the tip with the constant-curvature model only (--model cc)");
  }
  const RobotConfig& core = robot.core;
  DeviceRunStats run;
  const long size = explorationSize(core, options);
  run.composed = device.limit >= 0 ? std::min(size, device.limit) : size;

  SerialPort port = SerialPort::open(device.port, device.baud);
  for (const std::string& line : port.waitForBoot(device.boot_quiet_ms, device.boot_max_ms)) {
    std::fprintf(stderr, "device: %s\n", line.c_str());
  }
  Link link(port, device.timeout_ms);

  // The firmware must drive the robot the host predicts for: same segment count.
  run.firmware = link.request("version", "set-up");
  const std::string version = " " + run.firmware + " ";
  const size_t seg_pos = version.find(" segments ");
  if (seg_pos == std::string::npos ||
      std::atoi(version.c_str() + seg_pos + 10) != static_cast<int>(core.segment_count)) {
    throw DeviceError(cat("the firmware (`", run.firmware, "`) does not drive ",
                          std::to_string(core.segment_count), " segments like ", robot.name));
  }
  SavedSettings saved;
  saved.strict = link.request("strict", "set-up");
  saved.mapping = link.request("mapping", "set-up");
  saved.speed = link.request("speed", "set-up");
  saved.duration = link.request("duration", "set-up");

  double speed = device.speed_deg_per_s;
  if (speed <= 0) {
    speed = std::numeric_limits<double>::infinity();
    for (int i = 0; i < core.segment_count; ++i) {
      for (int k = 0; k < core.segments[i].tendon_count; ++k) {
        speed =
            std::min(speed, static_cast<double>(core.segments[i].tendons[k].servo.speed_deg_per_s));
      }
    }
    speed = std::floor(speed * 10.0) / 10.0;  // the protocol's tenths, never above the servo's
  }

  std::vector<DeviceMotion> motions;
  const auto start = std::chrono::steady_clock::now();
  try {
    // Strict: from here on a line that lost its checksum or number is refused, not executed.
    link.request("strict on", "set-up");
    link.request(std::string("mapping ") + (options.mapping == Mapping::kPaper ? "paper" : "cc"),
                 "set-up");
    link.request("speed " + formatNumber(speed), "set-up");
    // As fast as the speed limit allows: the fastest honest move the firmware makes.
    link.request("duration 0", "set-up");

    for (long index = 0; index < run.composed; ++index) {
      const Pose planned = explorationPose(core, options, index);
      std::string command = "pose";
      Pose sent{};
      for (int i = 0; i < core.segment_count; ++i) {
        const std::string t1 = formatNumber(planned.theta1_rad[i] * kDegPerRad);
        const std::string t2 = formatNumber(planned.theta2_rad[i] * kDegPerRad);
        command.append(" ").append(t1).append(" ").append(t2);
        // Predict for the numbers on the wire, not the unrounded plan.
        sent.theta1_rad[i] = static_cast<float>(std::strtod(t1.c_str(), nullptr) / kDegPerRad);
        sent.theta2_rad[i] = static_cast<float>(std::strtod(t2.c_str(), nullptr) / kDegPerRad);
      }
      DeviceMotion motion;
      motion.sample = evaluatePose(robot, sent, options);
      motion.sample.index = static_cast<int>(index);
      if (motion.sample.below_base) {
        ++run.skipped_below_base;
      } else {
        const std::string context = device.port + ": motion " + std::to_string(index);
        motion.pose_command = command;
        const std::string moved = link.request(command, context);
        // "move <ms> ms[ clamped <n>]"
        if (std::sscanf(moved.c_str(), "move %d ms", &motion.move_ms) != 1) {
          throw DeviceError(cat(context, ": unexpected answer to `", command, "`: `", moved, "`"));
        }
        const size_t clamped = moved.find("clamped ");
        if (clamped != std::string::npos)
          motion.clamped_reported = std::atoi(moved.c_str() + clamped + 8);
        motion.status_polls = waitForArrival(link, device.timeout_ms, context);
        for (int i = 0; i < core.segment_count; ++i) {
          for (int k = 0; k < core.segments[i].tendon_count; ++k) {
            DeviceServoState servo;
            servo.channel = core.segments[i].tendons[k].servo.channel;
            const std::string what = context + ", servo " + std::to_string(servo.channel);
            const std::string data = link.request("servo " + std::to_string(servo.channel), what);
            servo.angle_deg = numberField(data, "angle", what);
            servo.target_deg = numberField(data, "target", what);
            servo.pulse_us = numberField(data, "pulse", what);
            servo.ticks = static_cast<int>(numberField(data, "ticks", what));
            if (std::fabs(servo.angle_deg - servo.target_deg) > 0.011) {
              throw DeviceError(cat(what, ": not at its target after the move (`", data, "`)"));
            }
            motion.servos.push_back(servo);
          }
        }
        ++run.sent;
        motions.push_back(std::move(motion));
      }
      if (progress) progress(index + 1, run.composed, run.sent);
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    restore(link, saved);
  } catch (const DeviceError&) {
    // Leave the robot as it was found when it still answers; the first error is what counts.
    try {
      restore(link, saved);
    } catch (const std::exception&) {
    }
    throw;
  }
  run.lines = link.lines();
  if (stats) *stats = run;
  return motions;
}

void writeDeviceLogCsv(const RobotConfig& robot, const std::vector<DeviceMotion>& motions,
                       const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << "index";
  for (int i = 0; i < robot.segment_count; ++i)
    out << ",theta1_" << i << "_deg,theta2_" << i << "_deg";
  out << ",move_ms,clamped_reported,status_polls,tip_x_mm,tip_y_mm,tip_z_mm";
  for (int i = 0; i < robot.segment_count; ++i) {
    for (int k = 0; k < robot.segments[i].tendon_count; ++k) {
      const int ch = robot.segments[i].tendons[k].servo.channel;
      out << ",ch" << ch << "_angle_deg,ch" << ch << "_target_deg,ch" << ch << "_ticks,ch" << ch
          << "_host_ticks";
    }
  }
  out << "\n";
  out.setf(std::ios::fixed);
  out.precision(3);
  for (const DeviceMotion& m : motions) {
    const WorkspaceSample& s = m.sample;
    out << s.index;
    for (int i = 0; i < robot.segment_count; ++i) {
      out << "," << s.pose.theta1_rad[i] * kDegPerRad << "," << s.pose.theta2_rad[i] * kDegPerRad;
    }
    out << "," << m.move_ms << "," << m.clamped_reported << "," << m.status_polls;
    out << "," << s.tip_mm.x() << "," << s.tip_mm.y() << "," << s.tip_mm.z();
    size_t n = 0;
    for (int i = 0; i < robot.segment_count; ++i) {
      for (int k = 0; k < robot.segments[i].tendon_count; ++k, ++n) {
        const DeviceServoState& d = m.servos.at(n);
        out << "," << d.angle_deg << "," << d.target_deg << "," << d.ticks << ","
            << s.servos.servo[i][k].ticks;
      }
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace endo::host
