// The default ENDO as the firmware has it (kEndoRobot, generated from robots/endo.toml by
// `endo firmware-config`), so that core tests do not depend on the host's file loader and do
// not restate ENDO's numbers (tests/host checks that the file gives the same robot). Variants
// with other segment or tendon counts repeat ENDO's segment and servo, with the tendons evenly
// spaced and channels numbered segment by segment, and the pulleys re-derived by eq. (1).
#pragma once

#include "endo/core/angles.h"
#include "endo/core/pulley.h"
#include "endo/core/robot_config.h"
#include "endo/firmware/default_robot.h"

namespace endo::test {

inline RobotConfig endoLikeRobot(int segments = 3, int tendons = 4) {
  RobotConfig robot = kEndoRobot;
  if (segments == robot.segment_count && tendons == robot.segments[0].tendon_count) return robot;
  const SegmentConfig endo_segment = kEndoRobot.segments[0];
  robot.segment_count = static_cast<uint8_t>(segments);
  for (int i = 0; i < segments; ++i) {
    SegmentConfig& s = robot.segments[i];
    s = endo_segment;
    s.tendon_count = static_cast<uint8_t>(tendons);
    for (int k = 0; k < tendons; ++k) {
      TendonConfig& t = s.tendons[k];
      t = endo_segment.tendons[0];
      t.angle_rad = 6.2831853f * static_cast<float>(k) / static_cast<float>(tendons);
      t.servo.channel = static_cast<uint8_t>(tendons * i + k);
    }
  }
  // The gripper keeps ENDO's channel 12 unless the tendons need it.
  if (segments * tendons > robot.gripper.channel) robot.gripper.channel = kNoChannel;
  const float psi_max_rad = kPiF;  // robots/endo.toml: pull_range_deg = 180
  for (int i = 0; i < segments; ++i) {
    const float radius = pulleyRadius_mm(robot, static_cast<uint8_t>(i), psi_max_rad);
    for (int k = 0; k < tendons; ++k) robot.segments[i].tendons[k].servo.pulley_radius_mm = radius;
  }
  return robot;
}

}  // namespace endo::test
