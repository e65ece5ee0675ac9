// Tendon pull -> servo angle -> pulse -> PCA9685 ticks, limits and round trips.
#include <gtest/gtest.h>

#include <cmath>

#include "endo/core/actuation.h"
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

TEST(Pca9685, TicksHandComputed) {
  // ticks = pulse * osc / (1e6 * (prescale + 1)): 586 us -> 120.08 -> 120 (v1.0's SERVOMIN),
  // 2441 us -> 500.2 -> 500 (v1.0's SERVOMAX).
  EXPECT_EQ(pulseToTicks(586.0f, 25000000, 121), 120);
  EXPECT_EQ(pulseToTicks(2441.0f, 25000000, 121), 500);
  EXPECT_EQ(pulseToTicks(-5.0f, 25000000, 121), 0);
  EXPECT_EQ(pulseToTicks(1e6f, 25000000, 121), 4095);
  EXPECT_NEAR(ticksToPulse_us(500, 25000000, 121), 2440.0f, 0.01f);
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
