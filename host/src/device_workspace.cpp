// The paper's exploration through the robot: pose, wait for arrival, read the servos back.
#include "endo/host/device_workspace.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "endo/core/angles.h"

namespace endo::host {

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

  DeviceSession session(robot, device, options.mapping, [](const std::string& line) {
    std::fprintf(stderr, "device: %s\n", line.c_str());
  });
  run.firmware = session.firmware();
  std::vector<DeviceMotion> motions;
  const auto start = std::chrono::steady_clock::now();
  for (long index = 0; index < run.composed; ++index) {
    Pose sent;
    const std::vector<double> deg = wirePose(core, explorationPose(core, options, index), sent);
    DeviceMotion motion;
    motion.sample = evaluatePose(robot, sent, options);
    motion.sample.index = static_cast<int>(index);
    if (motion.sample.below_base) {
      ++run.skipped_below_base;
    } else {
      motion.pose_command = "pose";
      for (double v : deg) motion.pose_command.append(" ").append(formatNumber(v));
      DeviceMoveResult moved =
          session.movePose(deg, device.port + ": motion " + std::to_string(index));
      motion.move_ms = moved.move_ms;
      motion.clamped_reported = moved.clamped;
      motion.status_polls = moved.status_polls;
      motion.servos = std::move(moved.servos);
      ++run.sent;
      motions.push_back(std::move(motion));
    }
    if (progress) progress(index + 1, run.composed, run.sent);
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  session.restore();
  run.lines = session.client().stats().lines;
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
