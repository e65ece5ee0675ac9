// One strict conversation with the robot: open, boot, check, save and restore settings, and the
// move-then-read-back step every device command makes.
#include "endo/host/device_session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "endo/core/angles.h"

namespace endo::host {

namespace {

template <typename... Parts>
std::string cat(const Parts&... parts) {
  std::string out;
  ((out += parts), ...);
  return out;
}

/// The run's speed: the option, or the slowest tendon servo's no-load speed in the protocol's
/// tenths (never above the servo's, the fastest the firmware accepts).
double runSpeed(const RobotConfig& core, double option_deg_per_s) {
  if (option_deg_per_s > 0) return option_deg_per_s;
  double speed = std::numeric_limits<double>::infinity();
  for (int i = 0; i < core.segment_count; ++i) {
    for (int k = 0; k < core.segments[i].tendon_count; ++k) {
      speed =
          std::min(speed, static_cast<double>(core.segments[i].tendons[k].servo.speed_deg_per_s));
    }
  }
  return std::floor(speed * 10.0) / 10.0;
}

}  // namespace

std::vector<double> wirePose(const RobotConfig& core, const Pose& planned, Pose& sent,
                             int decimals) {
  std::vector<double> deg;
  sent = Pose{};
  for (int i = 0; i < core.segment_count; ++i) {
    const double t1 =
        std::strtod(formatNumber(planned.theta1_rad[i] * kDegPerRad, decimals).c_str(), nullptr);
    const double t2 =
        std::strtod(formatNumber(planned.theta2_rad[i] * kDegPerRad, decimals).c_str(), nullptr);
    deg.push_back(t1);
    deg.push_back(t2);
    // Predict for the numbers on the wire, not the unrounded plan.
    sent.theta1_rad[i] = static_cast<float>(t1 / kDegPerRad);
    sent.theta2_rad[i] = static_cast<float>(t2 / kDegPerRad);
  }
  return deg;
}

std::vector<int> tendonChannels(const RobotConfig& core) {
  std::vector<int> channels;
  for (int i = 0; i < core.segment_count; ++i)
    for (int k = 0; k < core.segments[i].tendon_count; ++k)
      channels.push_back(core.segments[i].tendons[k].servo.channel);
  return channels;
}

DeviceSession::DeviceSession(const RobotDescription& robot, const DeviceLinkOptions& link,
                             Mapping mapping, const BootLog& boot_log)
    : robot_(robot),
      link_(link),
      port_(std::make_unique<SerialPort>(SerialPort::open(link.port, link.baud))) {
  for (const std::string& line : port_->waitForBoot(link.boot_quiet_ms, link.boot_max_ms)) {
    if (boot_log) boot_log(line);
  }
  // Strict: a line that lost its checksum or number is refused, not executed.
  ClientOptions options;
  options.timeout_ms = link.timeout_ms;
  options.strict = true;
  client_ = std::make_unique<ProtocolClient>(*port_, options);
  const Capabilities& caps = client_->capabilities();
  if (caps.segments != static_cast<int>(robot.core.segment_count)) {
    throw DeviceError(cat("the firmware (`", caps.line, "`) does not drive ",
                          std::to_string(robot.core.segment_count), " segments like ", robot.name));
  }
  firmware_ = caps.line;
  saved_mapping_ = client_->call("mapping", "set-up");
  saved_speed_ = client_->call("speed", "set-up");
  saved_duration_ = client_->call("duration", "set-up");
  try {
    client_->call(std::string("mapping ") + mappingName(mapping), "set-up");
    client_->call("speed " + formatNumber(runSpeed(robot.core, link.speed_deg_per_s)), "set-up");
    // As fast as the speed limit allows: the fastest honest move the firmware makes.
    setDuration(0);
  } catch (const DeviceError&) {
    try {
      restore();
    } catch (const std::exception&) {
    }
    throw;
  }
}

DeviceSession::~DeviceSession() {
  if (restored_ || !client_) return;
  try {
    restore();
  } catch (const std::exception&) {
    // The robot may be gone; the error that ended the run is what the caller reports.
  }
}

void DeviceSession::setDuration(int ms, const std::string& context) {
  client_->call("duration " + std::to_string(ms), context);
}

void DeviceSession::restore() {
  restored_ = true;
  client_->call("mapping " + saved_mapping_, "restoring settings");
  client_->call("speed " + saved_speed_, "restoring settings");
  client_->call("duration " + saved_duration_, "restoring settings");
  client_->close();  // strict mode as it was found
}

std::vector<ServoReading> DeviceSession::readTendonServos(const std::string& context) {
  std::vector<ServoReading> servos;
  for (int channel : tendonChannels(robot_.core)) {
    servos.push_back(client_->servo(channel, context + ", servo " + std::to_string(channel)));
  }
  return servos;
}

DeviceMoveResult DeviceSession::arriveAndRead(const std::string& context) {
  DeviceMoveResult result;
  result.status_polls = client_->waitForArrival(context);
  result.servos = readTendonServos(context);
  for (const ServoReading& servo : result.servos) {
    if (std::fabs(servo.angle_deg - servo.target_deg) > 0.011) {
      throw DeviceError(cat(context, ", servo ", std::to_string(servo.channel),
                            ": not at its target after the move (angle ",
                            formatNumber(servo.angle_deg), ", target ",
                            formatNumber(servo.target_deg), ")"));
    }
  }
  return result;
}

DeviceMoveResult DeviceSession::movePose(const std::vector<double>& pose_deg,
                                         const std::string& context) {
  const MoveReply moved = client_->pose(pose_deg, context);
  DeviceMoveResult result = arriveAndRead(context);
  result.move_ms = moved.move_ms;
  result.clamped = moved.clamped;
  return result;
}

DeviceMoveResult DeviceSession::moveServos(const std::vector<std::pair<int, double>>& servo_deg,
                                           const std::string& context) {
  const int longest_ms = sendServos(servo_deg, context);
  DeviceMoveResult result = arriveAndRead(context);
  result.move_ms = longest_ms;
  return result;
}

int DeviceSession::sendServos(const std::vector<std::pair<int, double>>& servo_deg,
                              const std::string& context) {
  // Pipelined within the budget: the firmware starts each as it arrives, from where the servos
  // are, so the servos of one row move together.
  for (const auto& [channel, deg] : servo_deg) {
    client_->submit("servo " + std::to_string(channel) + " " + formatNumber(deg, 2));
  }
  int longest_ms = 0;
  for (const auto& [channel, deg] : servo_deg) {
    const Reply reply = client_->nextReply();
    const std::string what = context + ", servo " + std::to_string(channel);
    if (!reply.ok) {
      throw DeviceError(cat(what, ": `servo ", std::to_string(channel), " ", formatNumber(deg, 2),
                            "` answered error: ", reply.data));
    }
    int ms = 0;
    if (std::sscanf(reply.data.c_str(), "move %d ms", &ms) != 1) {
      throw DeviceError(cat(what, ": unexpected reply `", reply.final_line, "`"));
    }
    longest_ms = std::max(longest_ms, ms);
  }
  return longest_ms;
}

}  // namespace endo::host
