// Tendon pull -> servo angle -> pulse -> PCA9685 ticks, limits and round trips.
#include <gtest/gtest.h>

#include <cmath>

#include "endo/core/actuation.h"
#include "endo/core/board_config.h"
#include "endo/core/calibration.h"
#include "endo/core/mapping.h"
#include "endo_like_robot.hpp"

namespace endo {
namespace {

TEST(Pca9685, PrescaleHandComputed) {
  // round(25e6 / (4096 * 50)) - 1 = round(122.07) - 1 = 121
  EXPECT_EQ(pca9685Prescale(25000000, 50.0f), 121);
  // 27 MHz chip: round(131.84) - 1 = 131
  EXPECT_EQ(pca9685Prescale(27000000, 50.0f), 131);
  // Out of the legal range is clamped to 3..255.
  EXPECT_EQ(pca9685Prescale(25000000, 5000.0f), 3);
  EXPECT_EQ(pca9685Prescale(25000000, 10.0f), 255);
  // Period: 4096 * 122 / 25e6 s = 19988.48 us
  EXPECT_NEAR(pca9685FramePeriod_us(25000000, 121), 19988.48f, 0.01f);
}

TEST(Pca9685, IntegerPrescaleIsTheRoundedFormula) {
  // The board's integer form against the formula in double, for every oscillator the
  // calibration accepts (1 kHz steps) and the frame rates servos and LEDs use.
  for (uint32_t centihz : {5000u, 6000u, 4999u, 33000u, 100000u}) {
    for (uint32_t osc = kMinOscillator_hz; osc <= kMaxOscillator_hz; osc += 1000) {
      const double exact = std::floor(osc / (4096.0 * centihz / 100.0) + 0.5) - 1.0;
      const int expected = exact < 3 ? 3 : (exact > 255 ? 255 : static_cast<int>(exact));
      ASSERT_EQ(pca9685Prescale_centihz(osc, centihz), expected) << osc << " " << centihz;
    }
  }
  EXPECT_EQ(pca9685Prescale_centihz(25000000, 0), 255);
  EXPECT_EQ(pca9685Prescale_centihz(25000000, 300000), 3);
}

TEST(Pca9685, TickFactorIsExactlyRounded) {
  // osc / (16e6 (prescale + 1)) * 2^32, rounded: the long division against 64-bit arithmetic.
  for (uint32_t prescale = 3; prescale <= 255; ++prescale) {
    for (uint32_t osc = kMinOscillator_hz; osc <= kMaxOscillator_hz; osc += 99991) {
      const uint64_t d = 16000000ULL * (prescale + 1);
      const uint64_t expected = ((static_cast<uint64_t>(osc) << 32) + d / 2) / d;
      ASSERT_EQ(static_cast<uint64_t>(ticksPerPulseQ4_q32(osc, static_cast<uint8_t>(prescale))),
                expected)
          << osc << " " << prescale;
    }
  }
}

TEST(Pca9685, TicksHandComputed) {
  // ticks = pulse * osc / (1e6 * (prescale + 1)): 586 us -> 120.08 -> 120 (v1.0's SERVOMIN),
  // 2441 us -> 500.2 -> 500 (v1.0's SERVOMAX).
  EXPECT_EQ(pulseToTicks(586.0f, 25000000, 121), 120);
  EXPECT_EQ(pulseToTicks(2441.0f, 25000000, 121), 500);
  EXPECT_EQ(pulseToTicks(-5.0f, 25000000, 121), 0);
  EXPECT_EQ(pulseToTicks(1e6f, 25000000, 121), 4095);
  EXPECT_NEAR(ticksToPulse_us(500, 25000000, 121), 2440.0f, 0.01f);
}

// An MG996R as ENDO's robot file has it: 586..2441 us over 180 deg.
BoardServo mg996r() {
  ServoConfig servo{};
  servo.channel = 3;
  servo.direction = 1;
  servo.min_pulse_us = 586;
  servo.max_pulse_us = 2441;
  servo.range_deg = 180.0f;
  servo.zero_deg = 12.5f;
  servo.min_angle_deg = 5.0f;
  servo.max_angle_deg = 170.25f;
  servo.pulley_radius_mm = 5.5f;
  servo.speed_deg_per_s = 352.9f;
  BoardServo board{};
  EXPECT_TRUE(boardServo(servo, board));
  return board;
}

TEST(BoardServo, HoldsTheServoInCentidegreesAndThePullSlope) {
  const BoardServo s = mg996r();
  EXPECT_EQ(s.range_cdeg, 18000);
  EXPECT_EQ(s.zero_cdeg, 1250);
  EXPECT_EQ(s.min_cdeg, 500);
  EXPECT_EQ(s.max_cdeg, 17025);
  EXPECT_EQ(s.channel, 3);
  // 1855 us / 180 deg * (180 / pi) deg/rad / 5500 um * 16 * 2^16
  const double slope = 1855.0 / 180.0 * (180.0 / M_PI) / 5500.0 * 16.0 * 65536.0;
  EXPECT_NEAR(s.pulse_q4_per_um_q16, slope, 1.0);
  ServoConfig bad{};
  bad.direction = 1;
  bad.min_pulse_us = 586;
  bad.max_pulse_us = 2441;
  bad.pulley_radius_mm = 5.5f;
  BoardServo out{};
  bad.range_deg = 0.0f;
  EXPECT_FALSE(boardServo(bad, out));
  bad.range_deg = 180.0f;
  bad.max_angle_deg = 361.0f;  // robot files allow servo angles in 0..360 only
  EXPECT_FALSE(boardServo(bad, out));
  bad.max_angle_deg = 180.0f;
  bad.max_pulse_us = 586;  // no span
  EXPECT_FALSE(boardServo(bad, out));
}

TEST(BoardServo, AnglesAndPulsesConvertWithOneExactRounding) {
  // Every centidegree of the range and back, against the exact rational formulas, for a
  // servo and its reversed twin (pulses falling with the angle).
  for (bool reversed : {false, true}) {
    BoardServo s = mg996r();
    if (reversed) {
      s.min_pulse_us = 2441;
      s.max_pulse_us = 586;
    }
    const int64_t min_q4 = 16 * static_cast<int64_t>(s.min_pulse_us);
    const int64_t span_q4 = 16 * (static_cast<int64_t>(s.max_pulse_us) - s.min_pulse_us);
    for (int32_t cdeg = 0; cdeg <= 18000; ++cdeg) {
      const double exact_q4 = static_cast<double>(min_q4) +
                              static_cast<double>(cdeg) * static_cast<double>(span_q4) / 18000.0;
      const uint16_t q4 = angleToPulseQ4(s, cdeg);
      ASSERT_LE(std::fabs(q4 - exact_q4), 0.5) << cdeg;
      // A pulse step (1/16 us) is 0.006 deg: every centidegree comes back as it went.
      ASSERT_EQ(pulseQ4ToAngle_cdeg(s, q4), cdeg) << cdeg << (reversed ? " reversed" : "");
    }
  }
  const BoardServo s = mg996r();
  EXPECT_EQ(angleToPulseQ4(s, 0), 586 * 16);
  EXPECT_EQ(angleToPulseQ4(s, 18000), 2441 * 16);
  EXPECT_EQ(angleToPulseQ4(s, -500), 586 * 16 - 824);  // below 0 deg, unclamped: 5 x 164.9
  EXPECT_EQ(pulseQ4ToAngle_cdeg(s, 0), -5686);         // -9376 q4 at 1.6489 q4 per 0.01 deg
}

TEST(BoardServo, TheLineFromItsCalibrationIsTheFloatOne) {
  // servoLine of a ServoConfig goes through boardServo; its ends are the angle limits' pulses.
  const BoardServo s = mg996r();
  const ServoLine line = servoLine(s);
  EXPECT_EQ(line.zero_pulse_q4, angleToPulseQ4(s, 1250));
  EXPECT_EQ(line.min_pulse_q4, angleToPulseQ4(s, 500));
  EXPECT_EQ(line.max_pulse_q4, angleToPulseQ4(s, 17025));
  EXPECT_EQ(line.pulse_q4_per_um_q16, s.pulse_q4_per_um_q16);
  BoardServo reversed_horn = s;
  reversed_horn.direction = -1;
  EXPECT_EQ(servoLine(reversed_horn).pulse_q4_per_um_q16, -s.pulse_q4_per_um_q16);
}

TEST(BoardConfig, TheRobotInTheBoardsUnits) {
  RobotConfig robot = test::endoLikeRobot();
  BoardConfig board;
  // A gripper with a channel and nothing else (no pulses, no range) is refused.
  robot.gripper = GripperConfig{};
  robot.gripper.channel = 12;
  EXPECT_EQ(boardConfig(robot, board), MappingStatus::kBadGeometry);
  robot.gripper.min_pulse_us = 586;
  robot.gripper.max_pulse_us = 2441;
  robot.gripper.range_deg = 180.0f;
  robot.gripper.open_deg = 30.0f;
  robot.gripper.closed_deg = 10.0f;  // closing lowers the angle
  ASSERT_EQ(boardConfig(robot, board), MappingStatus::kOk);
  const BoardServo& gripper = board.servos[12];
  EXPECT_EQ(gripper.channel, 12);
  EXPECT_EQ(gripper.min_cdeg, 1000);
  EXPECT_EQ(gripper.max_cdeg, 3000);
  EXPECT_EQ(gripper.zero_cdeg, 3000);  // rests open
  EXPECT_EQ(gripper.pulse_q4_per_um_q16, 0);
  EXPECT_EQ(board.gripper_open_cdeg, 3000);
  EXPECT_EQ(board.gripper_closed_cdeg, 1000);
  EXPECT_EQ(board.geometry.segment_count, robot.segment_count);
  EXPECT_EQ(board.tendon_servo_count, 12);
  EXPECT_EQ(board.servo_count, robot.gripper.channel == kNoChannel ? 12 : 13);
  EXPECT_EQ(board.segment_length_um[0],
            static_cast<uint32_t>(std::lround(segmentLength_mm(robot.segments[0]) * 1000)));
  EXPECT_EQ(board.frame_centihz, 5000u);
  EXPECT_EQ(board.servos[5].channel, robot.segments[1].tendons[1].servo.channel);
  EXPECT_EQ(
      board.servo_speed_cdeg_per_s,
      static_cast<uint32_t>(std::lround(robot.segments[0].tendons[0].servo.speed_deg_per_s * 100)));
  RobotConfig bad = robot;
  bad.pca9685.frame_hz = 0.0f;
  EXPECT_EQ(boardConfig(bad, board), MappingStatus::kBadGeometry);
  bad = robot;
  bad.segments[2].tendons[1].servo.range_deg = 400.0f;
  EXPECT_EQ(boardConfig(bad, board), MappingStatus::kBadGeometry);
}

TEST(Servo, PullToAngleAndBack) {
  const RobotConfig robot = test::endoLikeRobot();
  ServoConfig servo = robot.segments[0].tendons[0].servo;
  // R = 5.4775 mm (eq. 1): a pull of R * pi/2 is a quarter turn.
  const float r = servo.pulley_radius_mm;
  EXPECT_NEAR(r, 5.47741f, 1e-3);
  EXPECT_NEAR(pullToServoAngle_deg(servo, r * 1.5707963f), 90.0f, 1e-3);
  servo.direction = -1;
  servo.zero_deg = 180.0f;
  EXPECT_NEAR(pullToServoAngle_deg(servo, r * 1.5707963f), 90.0f, 1e-3);
  EXPECT_NEAR(servoAngleToPull_mm(servo, 90.0f), r * 1.5707963f, 1e-4);
}

TEST(Servo, ClampsAndReports) {
  const RobotConfig robot = test::endoLikeRobot();
  ServoConfig servo = robot.segments[0].tendons[0].servo;
  servo.min_angle_deg = 10.0f;
  servo.max_angle_deg = 170.0f;
  float angle = 200.0f;
  EXPECT_EQ(clampServoAngle(servo, angle), kClampedHigh);
  EXPECT_FLOAT_EQ(angle, 170.0f);
  angle = -3.0f;
  EXPECT_EQ(clampServoAngle(servo, angle), kClampedLow);
  EXPECT_FLOAT_EQ(angle, 10.0f);
  angle = 90.0f;
  EXPECT_EQ(clampServoAngle(servo, angle), kWithinLimits);
  EXPECT_FLOAT_EQ(angle, 90.0f);
  // Float rounding on a limit is not a clamp, but the value still never passes the limit.
  angle = 170.0f + 1e-4f;
  EXPECT_EQ(clampServoAngle(servo, angle), kWithinLimits);
  EXPECT_FLOAT_EQ(angle, 170.0f);
  uint8_t limit = 0;
  const uint16_t ticks = servoAngleToTicks(servo, robot.pca9685, 500.0f, &limit);
  EXPECT_EQ(limit, kClampedHigh);
  EXPECT_EQ(ticks, servoAngleToTicks(servo, robot.pca9685, 170.0f, nullptr));
}

TEST(Servo, AngleTicksAngleRoundTripWithinOneTick) {
  // One tick is (prescale+1)/osc = 4.88 us = 180/(2441-586) * 4.88 = 0.474 deg.
  const RobotConfig robot = test::endoLikeRobot();
  const ServoConfig& servo = robot.segments[0].tendons[0].servo;
  const float one_tick_deg = 180.0f / (2441.0f - 586.0f) * 122.0f / 25.0f;
  for (float angle = 0.0f; angle <= 180.0f; angle += 0.25f) {
    const uint16_t ticks = servoAngleToTicks(servo, robot.pca9685, angle, nullptr);
    const float back = ticksToServoAngle_deg(servo, robot.pca9685, ticks);
    ASSERT_LE(std::fabs(back - angle), one_tick_deg) << angle;
  }
}

TEST(Servo, WholeRobotTargetsCountClamps) {
  // Paper mapping, all segments 90 deg to +X: psi_3 = 68.83 mm on a 16.43 mm pulley would be
  // 240 deg: clamped at 180 and reported; segment 1 exactly reaches 180 deg (eq. 1), no clamp.
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = 1.5707963f;
  TendonPulls pulls{};
  paperTendonPulls(robot, pose, pulls);
  ServoTargets targets{};
  const uint8_t clamped = pullsToServoTargets(robot, pulls, targets);
  EXPECT_EQ(targets.servo[0][0].limit, kWithinLimits);
  EXPECT_NEAR(targets.servo[0][0].angle_deg, 180.0f, 1e-3);
  EXPECT_EQ(targets.servo[2][0].limit, kClampedHigh);
  EXPECT_FLOAT_EQ(targets.servo[2][0].angle_deg, 180.0f);
  EXPECT_EQ(clamped, targets.clamped_count);
  EXPECT_GE(clamped, 1);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k) {
      EXPECT_LE(targets.servo[i][k].angle_deg, 180.0f);
      EXPECT_GE(targets.servo[i][k].angle_deg, 0.0f);
      EXPECT_LE(targets.servo[i][k].ticks, 500);
      EXPECT_GE(targets.servo[i][k].ticks, 120);
    }
}

}  // namespace
}  // namespace endo
