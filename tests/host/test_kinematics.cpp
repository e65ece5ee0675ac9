// Constant-curvature forward kinematics: hand computations and properties.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "endo/host/kinematics.hpp"
#include "endo_like_robot.hpp"

namespace endo::host {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Kinematics, StraightPoseIsTheStackOfDiscPitches) {
  const RobotConfig robot = test::endoLikeRobot();
  const SpineFrames frames = forwardKinematics(robot, straightPose());
  ASSERT_EQ(frames.discs.size(), 15u);
  for (size_t d = 0; d < frames.discs.size(); ++d) {
    // disc d+1's top face: (d+1) * (gap 6 + height 4) mm up the Z axis, no rotation
    EXPECT_NEAR((frames.discs[d].translation() - Eigen::Vector3d(0, 0, 10.0 * (d + 1))).norm(), 0,
                1e-9);
    EXPECT_NEAR((frames.discs[d].linear() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  }
  EXPECT_NEAR(frames.tip.translation().z(), 150.0, 1e-9);
}

TEST(Kinematics, QuarterCircleHandComputed) {
  // One 50 mm segment bent 90 deg towards +X: radius 100/pi; tip at (R, 0, R), tip axis +X.
  RobotConfig robot = test::endoLikeRobot(1);
  Pose pose = straightPose();
  pose.theta2_rad[0] = static_cast<float>(kPi / 2);
  const Frame tip = tipFrame(robot, pose);
  const double r = 50.0 / (kPi / 2);
  EXPECT_NEAR(tip.translation().x(), r, 1e-4);
  EXPECT_NEAR(tip.translation().y(), 0, 1e-9);
  EXPECT_NEAR(tip.translation().z(), r, 1e-4);
  EXPECT_NEAR(tip.linear().col(2).x(), 1.0, 1e-6);
  // Bending towards +Y instead puts the tip at (0, R, R).
  pose.theta1_rad[0] = static_cast<float>(kPi / 2);
  EXPECT_NEAR(tipFrame(robot, pose).translation().y(), r, 1e-4);
}

TEST(Kinematics, SmoothThroughZeroBend) {
  // No division by zero, and the tip moves continuously as theta2 crosses 0.
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = -100e-6f;
  Eigen::Vector3d previous = tipFrame(robot, pose).translation();
  for (int n = -100; n <= 100; ++n) {
    for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = static_cast<float>(n * 1e-6);
    const Eigen::Vector3d tip = tipFrame(robot, pose).translation();
    ASSERT_TRUE(tip.allFinite());
    // one step of 1e-6 rad per segment moves the tip by at most ~ 3 * 150 mm * 1e-6
    EXPECT_LT((tip - previous).norm(), 1e-3);
    previous = tip;
  }
  EXPECT_NEAR(sinc(0.0), 1.0, 1e-15);
  EXPECT_NEAR(cosc(0.0), 0.0, 1e-15);
  EXPECT_NEAR(sinc(1e-5), std::sin(1e-5) / 1e-5, 1e-15);
  EXPECT_NEAR(cosc(2e-4), (1 - std::cos(2e-4)) / 2e-4, 1e-12);
}

TEST(Kinematics, PropertiesOnRandomPoses) {
  // The tip is never farther from the base than the arc length; rotations stay orthonormal;
  // every disc lies a pitch (chord <= pitch) from the previous one.
  const RobotConfig robot = test::endoLikeRobot();
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> direction(0.0f, static_cast<float>(2 * kPi));
  std::uniform_real_distribution<float> bend(0.0f, static_cast<float>(kPi));
  for (int trial = 0; trial < 2000; ++trial) {
    Pose pose = straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = direction(rng);
      pose.theta2_rad[i] = bend(rng);
    }
    const SpineFrames frames = forwardKinematics(robot, pose);
    ASSERT_LE(frames.tip.translation().norm(), 150.0 + 1e-9);
    Eigen::Vector3d previous = Eigen::Vector3d::Zero();
    for (const Frame& disc : frames.discs) {
      const Eigen::Matrix3d r = disc.linear();
      ASSERT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
      ASSERT_NEAR(r.determinant(), 1.0, 1e-9);
      ASSERT_LE((disc.translation() - previous).norm(), 10.0 + 1e-9);
      previous = disc.translation();
    }
    ASSERT_NEAR((frames.tip.translation() - frames.discs.back().translation()).norm(), 0, 1e-9);
  }
}

TEST(Kinematics, NoTwistKeepsTendonHolesAligned) {
  // Rz(t1) Ry(a) Rz(-t1): the x-axis of the tip frame has no component that would rotate the
  // tendon holes about the spine: for a planar bend in X-Z the tip frame's y-axis stays +Y.
  RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = 0.7f;
  const Frame tip = tipFrame(robot, pose);
  EXPECT_NEAR((tip.linear().col(1) - Eigen::Vector3d::UnitY()).norm(), 0, 1e-9);
  EXPECT_NEAR(tip.linear().col(2).y(), 0, 1e-9);
}

TEST(Kinematics, PolylineStartsAtBaseAndEndsAtTip) {
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  pose.theta1_rad[1] = 1.0f;
  pose.theta2_rad[1] = 1.2f;
  const auto line = backbonePolyline(robot, pose, 8);
  ASSERT_EQ(line.size(), 25u);
  EXPECT_NEAR(line.front().norm(), 0, 1e-12);
  EXPECT_NEAR((line.back() - tipFrame(robot, pose).translation()).norm(), 0, 1e-9);
}

}  // namespace
}  // namespace endo::host
