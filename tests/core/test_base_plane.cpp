// The base-plane rule (base_plane.h): hand-computed arcs, and motions that only touch z = 0.
#include <gtest/gtest.h>

#include <cmath>

#include "endo/core/angles.h"
#include "endo/core/base_plane.h"
#include "endo_like_robot.hpp"

namespace endo {
namespace {

Pose bends(float theta1_deg, float a_deg, float b_deg, float c_deg) {
  Pose pose = straightPose();
  const float t2[3] = {a_deg, b_deg, c_deg};
  for (int i = 0; i < 3; ++i) {
    pose.theta1_rad[i] = theta1_deg * kRadPerDegF;
    pose.theta2_rad[i] = t2[i] * kRadPerDegF;
  }
  return pose;
}

const float kEndoLengths_mm[3] = {50.0f, 50.0f, 50.0f};

TEST(BasePlane, StraightSpineStaysOnTheBase) {
  float lowest = 1;
  EXPECT_FALSE(crossesBasePlane(3, kEndoLengths_mm, straightPose(), &lowest));
  EXPECT_EQ(lowest, 0.0f);
}

TEST(BasePlane, OneArcPastAHalfTurnHandComputed) {
  // One 50 mm segment bent 200 deg: an arc of radius r = 50 / (200 pi / 180) = 14.3239 mm whose
  // height is r sin(a) at angle a; the lowest sampled point is the end, r sin(200 deg).
  const float length[1] = {50.0f};
  Pose pose = straightPose();
  pose.theta2_rad[0] = 200.0f * kRadPerDegF;
  const double r = 50.0 / (200.0 * kRadPerDeg);
  EXPECT_NEAR(lowestBackboneZ_mm(1, length, pose, kBasePlaneSamples),
              r * std::sin(200.0 * kRadPerDeg), 1e-4);
  EXPECT_TRUE(crossesBasePlane(1, length, pose, nullptr));
  // One sample per segment checks only the end: the same point here.
  EXPECT_NEAR(lowestBackboneZ_mm(1, length, pose, 1), r * std::sin(200.0 * kRadPerDeg), 1e-4);
}

TEST(BasePlane, MotionsThatOnlyTouchTheBaseAreKept) {
  // Three 60 deg bends the same way end exactly on z = 0 (a half turn in all); float rounding
  // puts the tip a few 1e-6 mm below it, within the tolerance.
  for (float theta1 : {0.0f, 90.0f, 180.0f, 270.0f, 45.0f}) {
    SCOPED_TRACE(theta1);
    float lowest = 0;
    EXPECT_FALSE(crossesBasePlane(3, kEndoLengths_mm, bends(theta1, 60, 60, 60), &lowest));
    EXPECT_LE(lowest, 0.0f);
    EXPECT_GT(lowest, -basePlaneTolerance_mm(3, kEndoLengths_mm));
  }
  // 90 + 90 + 90 deg the same way: the last segment hangs below the base.
  float lowest = 0;
  EXPECT_TRUE(crossesBasePlane(3, kEndoLengths_mm, bends(0, 90, 90, 90), &lowest));
  EXPECT_LT(lowest, -10.0f);
  // 60 + 60 + 61 deg: past the half turn by a degree, far beyond the tolerance.
  EXPECT_TRUE(crossesBasePlane(3, kEndoLengths_mm, bends(0, 60, 60, 61), nullptr));
}

TEST(BasePlane, ToleranceScalesWithTheSpine) {
  EXPECT_FLOAT_EQ(basePlaneTolerance_mm(3, kEndoLengths_mm), 1.5e-3f);
  const float long_spine[2] = {400.0f, 600.0f};
  EXPECT_FLOAT_EQ(basePlaneTolerance_mm(2, long_spine), 1e-2f);
}

}  // namespace
}  // namespace endo
