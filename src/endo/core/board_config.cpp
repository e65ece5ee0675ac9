#include "board_config.h"

#include "fixed_point.h"

namespace endo {

MappingStatus boardConfig(const RobotConfig& robot, BoardConfig& out) {
  out = BoardConfig();
  const MappingStatus geometry = robotGeometry(robot, out.geometry);
  if (geometry != MappingStatus::kOk) return geometry;
  uint8_t s = 0;
  float slowest_deg_per_s = 0.0f;
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    const SegmentConfig& segment = robot.segments[i];
    out.segment_length_um[i] =
        static_cast<uint32_t>(roundToInt(segmentLength_mm(segment) * 1000.0f));
    for (uint8_t k = 0; k < segment.tendon_count; ++k, ++s) {
      const ServoConfig& servo = segment.tendons[k].servo;
      if (s >= kMaxServos - 1 || !boardServo(servo, out.servos[s])) {
        return MappingStatus::kBadGeometry;
      }
      const float v = servo.speed_deg_per_s;
      if (v >= 0.01f && (slowest_deg_per_s == 0.0f || v < slowest_deg_per_s)) {
        slowest_deg_per_s = v;
      }
    }
  }
  out.tendon_servo_count = s;
  out.servo_count = s;
  out.servo_speed_cdeg_per_s = slowest_deg_per_s > 0.0f && slowest_deg_per_s < 1e6f
                                   ? static_cast<uint32_t>(roundToInt(slowest_deg_per_s * 100.0f))
                                   : kNoServoSpeed_cdeg_per_s;
  const GripperConfig& g = robot.gripper;
  if (g.channel != kNoChannel) {
    // The gripper as a servo: its limits are its open and closed positions, its rest (zero)
    // the open one; it pulls no tendon, so its slope is 0.
    const bool opens_low = g.open_deg < g.closed_deg;
    ServoConfig servo = ServoConfig();
    servo.channel = g.channel;
    servo.direction = 1;
    servo.min_pulse_us = g.min_pulse_us;
    servo.max_pulse_us = g.max_pulse_us;
    servo.range_deg = g.range_deg;
    servo.zero_deg = g.open_deg;
    servo.min_angle_deg = opens_low ? g.open_deg : g.closed_deg;
    servo.max_angle_deg = opens_low ? g.closed_deg : g.open_deg;
    servo.pulley_radius_mm = 1.0f;
    BoardServo& gripper = out.servos[s];
    if (!(g.open_deg >= 0.0f && g.open_deg <= g.range_deg && g.closed_deg >= 0.0f &&
          g.closed_deg <= g.range_deg) ||
        !boardServo(servo, gripper)) {
      return MappingStatus::kBadGeometry;
    }
    gripper.pulse_q4_per_um_q16 = 0;
    out.gripper_open_cdeg = gripper.zero_cdeg;
    out.gripper_closed_cdeg = opens_low ? gripper.max_cdeg : gripper.min_cdeg;
    out.servo_count = static_cast<uint8_t>(s + 1);
  }
  out.i2c_address = robot.pca9685.i2c_address;
  out.oscillator_hz = robot.pca9685.oscillator_hz;
  const float frame_hz = robot.pca9685.frame_hz;
  if (!(frame_hz > 0.0f && frame_hz <= 2000.0f)) return MappingStatus::kBadGeometry;
  out.frame_centihz = static_cast<uint32_t>(roundToInt(frame_hz * 100.0f));
  return MappingStatus::kOk;
}

}  // namespace endo
