// The paper's exploration through the robot: pose, wait for arrival, read the servos back.
#include "endo/host/device_workspace.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>

#include "endo/core/angles.h"

namespace endo::host {

namespace {

/// Concatenates message parts in one string (no temporaries per `+`).
template <typename... Parts>
std::string cat(const Parts&... parts) {
  std::string out;
  ((out += parts), ...);
  return out;
}

/// The firmware must drive the robot the host predicts for: same segment count.
std::string checkFirmware(ProtocolClient& client, const RobotDescription& robot) {
  const Capabilities& caps = client.capabilities();
  if (caps.segments != static_cast<int>(robot.core.segment_count)) {
    throw DeviceError(cat("the firmware (`", caps.line, "`) does not drive ",
                          std::to_string(robot.core.segment_count), " segments like ", robot.name));
  }
  return caps.line;
}

/// The device settings the run changes, read before and written back after.
struct SavedSettings {
  std::string mapping, speed, duration;
};

SavedSettings readSettings(ProtocolClient& client) {
  SavedSettings saved;
  saved.mapping = client.call("mapping", "set-up");
  saved.speed = client.call("speed", "set-up");
  saved.duration = client.call("duration", "set-up");
  return saved;
}

void restore(ProtocolClient& client, const SavedSettings& saved) {
  client.call("mapping " + saved.mapping, "restoring settings");
  client.call("speed " + saved.speed, "restoring settings");
  client.call("duration " + saved.duration, "restoring settings");
  client.close();  // strict mode as it was found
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

/// The pose of a motion in the protocol's decimals, and the pose those decimals mean.
std::vector<double> wirePose(const RobotConfig& core, const Pose& planned, Pose& sent) {
  std::vector<double> deg;
  sent = Pose{};
  for (int i = 0; i < core.segment_count; ++i) {
    const double t1 =
        std::strtod(formatNumber(planned.theta1_rad[i] * kDegPerRad).c_str(), nullptr);
    const double t2 =
        std::strtod(formatNumber(planned.theta2_rad[i] * kDegPerRad).c_str(), nullptr);
    deg.push_back(t1);
    deg.push_back(t2);
    // Predict for the numbers on the wire, not the unrounded plan.
    sent.theta1_rad[i] = static_cast<float>(t1 / kDegPerRad);
    sent.theta2_rad[i] = static_cast<float>(t2 / kDegPerRad);
  }
  return deg;
}

/// Sends one motion's pose, waits for arrival and reads every tendon servo back.
void runMotion(ProtocolClient& client, const RobotConfig& core, const std::vector<double>& deg,
               const std::string& context, DeviceMotion& motion) {
  motion.pose_command = "pose";
  for (double v : deg) motion.pose_command.append(" ").append(formatNumber(v));
  const MoveReply moved = client.pose(deg, context);
  motion.move_ms = moved.move_ms;
  motion.clamped_reported = moved.clamped;
  motion.status_polls = client.waitForArrival(context);
  for (int i = 0; i < core.segment_count; ++i) {
    for (int k = 0; k < core.segments[i].tendon_count; ++k) {
      const int channel = core.segments[i].tendons[k].servo.channel;
      const std::string what = context + ", servo " + std::to_string(channel);
      const ServoReading servo = client.servo(channel, what);
      if (std::fabs(servo.angle_deg - servo.target_deg) > 0.011) {
        throw DeviceError(cat(what, ": not at its target after the move (angle ",
                              formatNumber(servo.angle_deg), ", target ",
                              formatNumber(servo.target_deg), ")"));
      }
      motion.servos.push_back(servo);
    }
  }
}

}  // namespace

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
  // Strict: a line that lost its checksum or number is refused, not executed.
  ClientOptions client_options;
  client_options.timeout_ms = device.timeout_ms;
  client_options.strict = true;
  ProtocolClient client(port, client_options);
  run.firmware = checkFirmware(client, robot);
  const SavedSettings saved = readSettings(client);

  std::vector<DeviceMotion> motions;
  const auto start = std::chrono::steady_clock::now();
  try {
    client.call(std::string("mapping ") + (options.mapping == Mapping::kPaper ? "paper" : "cc"),
                "set-up");
    client.call("speed " + formatNumber(runSpeed(core, device.speed_deg_per_s)), "set-up");
    // As fast as the speed limit allows: the fastest honest move the firmware makes.
    client.call("duration 0", "set-up");

    for (long index = 0; index < run.composed; ++index) {
      Pose sent;
      const std::vector<double> deg = wirePose(core, explorationPose(core, options, index), sent);
      DeviceMotion motion;
      motion.sample = evaluatePose(robot, sent, options);
      motion.sample.index = static_cast<int>(index);
      if (motion.sample.below_base) {
        ++run.skipped_below_base;
      } else {
        runMotion(client, core, deg, device.port + ": motion " + std::to_string(index), motion);
        ++run.sent;
        motions.push_back(std::move(motion));
      }
      if (progress) progress(index + 1, run.composed, run.sent);
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    restore(client, saved);
  } catch (const DeviceError&) {
    // Leave the robot as it was found when it still answers; the first error is what counts.
    try {
      restore(client, saved);
    } catch (const std::exception&) {
    }
    throw;
  }
  run.lines = client.stats().lines;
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
