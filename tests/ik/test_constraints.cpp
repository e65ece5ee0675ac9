// IK behaviour at the edges: the singular straight pose, the workspace boundary, targets below
// the base, unreachable targets, servo limits, direction targets, goals, a path across the
// axis and a variant robot.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "endo/host/ik/ik.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host::ik {
namespace {

constexpr double kPi = 3.14159265358979323846;

const RobotDescription& endo() {
  static const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  return robot;
}

IkSolver ccSolver(const RobotConfig& robot, Mapping mapping = Mapping::kPaper,
                  SecondaryGoal goal = SecondaryGoal::kClosest) {
  IkOptions options;
  options.constraints.mapping = mapping;
  options.goal = goal;
  return makeBendingSolver(robot, makeConstantCurvatureModel(robot), options);
}

TEST(IkEdges, StraightSingularPose) {
  IkSolver solver = ccSolver(endo().core);
  const IkResult r = solver.solve({Eigen::Vector3d(0, 0, 150), std::nullopt});
  ASSERT_TRUE(r.ok()) << r.message;
  for (int i = 0; i < 3; ++i) EXPECT_LT(r.pose.theta2_rad[i], 1e-3);
  // Just off the axis: the solver leaves the singular pose in the right direction.
  const IkResult near = solver.solve({Eigen::Vector3d(0.5, -0.5, 149.9), std::nullopt});
  ASSERT_TRUE(near.ok()) << near.message;
  EXPECT_LT(near.position_error_mm, 1e-3);
}

TEST(IkEdges, BeyondTheReachIsUnreachableWithTheNearestPoint) {
  IkSolver solver = ccSolver(endo().core);
  const IkResult r = solver.solve({Eigen::Vector3d(0, 0, 170), std::nullopt});
  ASSERT_EQ(r.status, IkStatus::kUnreachable) << r.message;
  // The nearest reachable point to a target above the straight tip is the straight tip.
  EXPECT_LT((r.nearest_mm - Eigen::Vector3d(0, 0, 150)).norm(), 0.01);
  EXPECT_NEAR(r.nearest_distance_mm, 20.0, 0.01);
  EXPECT_NE(r.message.find("nearest reachable point"), std::string::npos);
}

TEST(IkEdges, BelowTheBaseIsUnreachable) {
  IkSolver solver = ccSolver(endo().core);
  const IkResult r = solver.solve({Eigen::Vector3d(60, 0, -20), std::nullopt});
  ASSERT_EQ(r.status, IkStatus::kUnreachable) << r.message;
  EXPECT_GE(r.nearest_mm.z(), -1e-6);  // the nearest point respects the base plane
  EXPECT_GE(r.report.min_z_mm, -1e-6);
  EXPECT_LT(r.nearest_distance_mm, 25.0);  // (63.7, 0, 0) is reachable: 20.4 mm away
}

TEST(IkEdges, WorkspaceBoundaryTargets) {
  // Every segment at its maximum bend in one plane: a tip on the boundary of the workspace.
  const RobotConfig& robot = endo().core;
  for (double azimuth : {0.0, 0.7, 2.0}) {
    Pose pose = straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = static_cast<float>(azimuth);
      pose.theta2_rad[i] = i == 0 ? robot.segments[i].max_bend_rad : 0.3f;
    }
    ASSERT_GE(lowestBackboneZ_mm(robot, pose, 16), 0.0);
    const Eigen::Vector3d target = tipFrame(robot, pose).translation();
    IkSolver solver = ccSolver(robot, Mapping::kConstantCurvature);
    const IkResult r = solver.solve({target, std::nullopt});
    ASSERT_TRUE(r.ok()) << r.message;
    for (int i = 0; i < 3; ++i)
      EXPECT_LE(r.pose.theta2_rad[i], robot.segments[i].max_bend_rad + 1e-6);
    // Slightly outside the boundary (radially outwards): unreachable, nearest near the target.
    const Eigen::Vector3d outside =
        target + 3.0 * Eigen::Vector3d(std::cos(azimuth), std::sin(azimuth), 0);
    const IkResult o = solver.solve({outside, std::nullopt});
    if (o.ok()) continue;  // another shape may reach it; then it must be exact
    EXPECT_EQ(o.status, IkStatus::kUnreachable);
    EXPECT_LE(o.nearest_distance_mm, 3.0 + 1e-6);
  }
}

TEST(IkEdges, ServoLimitsOfThePaperMappingAreNeverPassed) {
  // Under the paper mapping the distal servos clamp at large bends (the compounding of the
  // progressive rule): targets that need them must be reached another way or refused.
  const RobotConfig& robot = endo().core;
  ConstraintOptions rules;
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = robot.segments[i].max_bend_rad;
  const ConstraintReport report = checkCommand(robot, pose, rules);
  ASSERT_FALSE(report.feasible);  // the premise: this configuration clamps
  EXPECT_GT(report.over_limit, 0);
  IkSolver solver = ccSolver(robot, Mapping::kPaper);
  const IkResult r = solver.solve({tipFrame(robot, pose).translation(), std::nullopt});
  if (r.ok()) {
    EXPECT_TRUE(checkCommand(robot, r.pose, rules).feasible);
    EXPECT_EQ(r.report.over_limit, 0);
  } else {
    EXPECT_FALSE(r.message.empty());
  }
}

TEST(IkEdges, DirectionTargetsUseFiveOfSix) {
  const RobotConfig& robot = endo().core;
  Pose truth = straightPose();
  truth.theta1_rad[0] = 0.3f;
  truth.theta2_rad[0] = 0.6f;
  truth.theta1_rad[1] = 2.0f;
  truth.theta2_rad[1] = 0.5f;
  truth.theta1_rad[2] = 4.0f;
  truth.theta2_rad[2] = 0.9f;
  const Frame tip = tipFrame(robot, truth);
  IkSolver solver = ccSolver(robot, Mapping::kConstantCurvature);
  const IkResult r = solver.solve({tip.translation(), Eigen::Vector3d(tip.linear().col(2))});
  ASSERT_TRUE(r.ok()) << r.message;
  const Frame back = tipFrame(robot, r.pose);
  EXPECT_LT((back.translation() - tip.translation()).norm(), 0.05);
  EXPECT_LT(std::acos(std::min(1.0, back.linear().col(2).dot(tip.linear().col(2)))), 2e-3);
}

TEST(IkEdges, GoalsChooseAmongSolutions) {
  const RobotConfig& robot = endo().core;
  const Eigen::Vector3d target(30, 10, 135);
  IkSolver least = ccSolver(robot, Mapping::kConstantCurvature, SecondaryGoal::kLeastBending);
  const IkResult a = least.solve({target, std::nullopt});
  ASSERT_TRUE(a.ok()) << a.message;
  // Closest to a given pose bent the other way: a different answer, nearer that pose.
  IkSolver closest = ccSolver(robot, Mapping::kConstantCurvature, SecondaryGoal::kClosest);
  Pose from = straightPose();
  from.theta1_rad[0] = static_cast<float>(kPi);
  from.theta2_rad[0] = 0.5f;
  from.theta2_rad[1] = 0.9f;
  const Eigen::VectorXd ref = bendingFromPose(robot, from);
  const IkResult b = closest.solveFrom({target, std::nullopt}, ref);
  ASSERT_TRUE(b.ok()) << b.message;
  EXPECT_LT((b.x - ref).norm(), (a.x - ref).norm());
  EXPECT_LT(a.x.squaredNorm(), b.x.squaredNorm());
  IkSolver mid = ccSolver(robot, Mapping::kConstantCurvature, SecondaryGoal::kMidRange);
  EXPECT_TRUE(mid.solve({target, std::nullopt}).ok());
}

TEST(IkEdges, PathAcrossTheAxisStaysWarmAndSmooth) {
  // A line through the spine's axis: the singular straight configuration of the distal
  // segments is crossed; every point solves warm, without jumps in the bending vectors.
  const RobotConfig& robot = endo().core;
  IkSolver solver = ccSolver(robot, Mapping::kConstantCurvature);
  Eigen::VectorXd previous;
  int warm = 0;
  for (int k = 0; k <= 100; ++k) {
    const Eigen::Vector3d target(-30 + 0.6 * k, 5, 140);
    const IkResult r = solver.solve({target, std::nullopt});
    ASSERT_TRUE(r.ok()) << "point " << k << ": " << r.message;
    warm += r.warm ? 1 : 0;
    if (previous.size()) {
      EXPECT_LT((r.x - previous).norm(), 0.1) << "point " << k;
    }
    previous = r.x;
  }
  EXPECT_GE(warm, 100);
}

TEST(IkEdges, VariantRobotTwoSegmentsThreeTendons) {
  const RobotDescription variant = loadRobotDescription(
      std::string(ENDO_SOURCE_DIR) + "/tests/firmware_config/variant_robot.toml");
  ASSERT_EQ(variant.segmentCount(), 2);
  for (ShapeModel model :
       {ShapeModel::kConstantCurvature, ShapeModel::kPiecewiseConstantCurvature}) {
    IkOptions options;
    options.constraints.mapping = Mapping::kConstantCurvature;
    IkSolver solver = makeSolver(variant, model, CosseratCommand::kConfiguration, options);
    // Configurations the variant's servos can make (its second segment's reversed servos
    // pull at most 2.1 mm: 10 deg from the calibrated zero to the lower limit).
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> unit(0, 1);
    for (int t = 0; t < 5; ++t) {
      Pose truth = straightPose();
      for (int i = 0; i < 2; ++i) {
        truth.theta1_rad[i] = static_cast<float>(2 * kPi * unit(rng));
        truth.theta2_rad[i] = static_cast<float>(variant.core.segments[i].max_bend_rad * unit(rng));
      }
      if (!checkCommand(variant.core, truth, options.constraints).feasible) {
        --t;
        continue;
      }
      const TipState tip = kinematicTip(variant.core, truth,
                                        model == ShapeModel::kPiecewiseConstantCurvature, nullptr);
      solver.reset();
      const IkResult r = solver.solve({tip.position_mm, std::nullopt});
      ASSERT_TRUE(r.ok()) << r.message;
      EXPECT_EQ(r.x.size(), 4);
      EXPECT_LT(r.position_error_mm, 0.05);
      EXPECT_TRUE(checkCommand(variant.core, r.pose, options.constraints).feasible);
    }
  }
}

TEST(IkEdges, BadTargetsAreFailuresNotAnswers) {
  IkSolver solver = ccSolver(endo().core);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve({Eigen::Vector3d(nan, 0, 100), std::nullopt}).status, IkStatus::kFailed);
  EXPECT_EQ(solver.solve({Eigen::Vector3d(0, 0, 100), Eigen::Vector3d::Zero()}).status,
            IkStatus::kFailed);
}

}  // namespace
}  // namespace endo::host::ik
