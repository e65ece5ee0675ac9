// FK -> IK -> FK round trips on the default ENDO for the kinematic models and both mappings,
// on tips of random configurations within the limits.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "endo/host/ik/solver.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host::ik {
namespace {

const RobotDescription& endo() {
  static const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  return robot;
}

// A random configuration that the mapping can command (servo limits, base plane).
Pose feasiblePose(std::mt19937& rng, const RobotConfig& robot, const ConstraintOptions& rules) {
  std::uniform_real_distribution<double> unit(0, 1);
  for (;;) {
    Pose pose = straightPose();
    for (int i = 0; i < robot.segment_count; ++i) {
      pose.theta1_rad[i] = static_cast<float>(6.283185307 * unit(rng));
      pose.theta2_rad[i] = static_cast<float>(robot.segments[i].max_bend_rad * unit(rng));
    }
    if (checkCommand(robot, pose, rules).feasible) return pose;
  }
}

struct Case {
  bool pcc;
  Mapping mapping;
};

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, RandomReachableTargetsSolveWithin50um) {
  const RobotConfig& robot = endo().core;
  IkOptions options;
  options.constraints.mapping = GetParam().mapping;
  IkSolver solver = makeBendingSolver(robot,
                                      GetParam().pcc ? makePiecewiseConstantCurvatureModel(robot)
                                                     : makeConstantCurvatureModel(robot),
                                      options);
  std::mt19937 rng(7);
  const int n = 150;
  int solved = 0;
  for (int t = 0; t < n; ++t) {
    const Pose truth = feasiblePose(rng, robot, options.constraints);
    const TipState tip = kinematicTip(robot, truth, GetParam().pcc, nullptr);
    solver.reset();
    const IkResult r = solver.solve({tip.position_mm, std::nullopt});
    if (!r.ok()) {
      ADD_FAILURE() << "target " << tip.position_mm.transpose() << ": " << r.message;
      continue;
    }
    // FK of the returned command (float, as the board gets it) lands on the target.
    const TipState back = kinematicTip(robot, r.pose, GetParam().pcc, nullptr);
    EXPECT_LT((back.position_mm - tip.position_mm).norm(), 0.05);
    EXPECT_TRUE(checkCommand(robot, r.pose, options.constraints).feasible);
    ++solved;
  }
  EXPECT_GE(solved, n * 995 / 1000);
}

INSTANTIATE_TEST_SUITE_P(Models, RoundTrip,
                         ::testing::Values(Case{false, Mapping::kPaper},
                                           Case{false, Mapping::kConstantCurvature},
                                           Case{true, Mapping::kPaper},
                                           Case{true, Mapping::kConstantCurvature}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return std::string(info.param.pcc ? "Pcc" : "Cc") +
                                  (info.param.mapping == Mapping::kPaper ? "Paper" : "CcMapping");
                         });

}  // namespace
}  // namespace endo::host::ik

#include "endo/host/ik/cosserat_model.hpp"

namespace endo::host::ik {
namespace {

// The rod driven by what the servos make of a configuration: the pulls of their clamped
// angles (a tendon asked to pay out past the servo's zero stays at the zero).
mechanics::CosseratResult rodTip(const RobotDescription& robot, Mapping mapping, const Pose& pose,
                                 const mechanics::CosseratOptions& options,
                                 TendonPulls* made = nullptr) {
  TendonPulls pulls{}, achieved{};
  tendonPulls(mapping, robot.core, pose, pulls);
  ServoTargets servos{};
  pullsToServoTargets(robot.core, pulls, servos);
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
      achieved.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo,
                                                   servos.servo[i][k].angle_deg);
  if (made) *made = achieved;
  return mechanics::solveDisplacements(robot, achieved, options);
}

// Whether a rod solution keeps its whole backbone above the base plane.
bool aboveBase(const mechanics::CosseratResult& r) {
  for (const mechanics::BackboneSample& s : r.samples)
    if (s.position_mm.z() < 0) return false;
  return true;
}

// Cosserat round trips: the rod's tip for a command the servos can make is the target; IK
// must find a command whose predicted tip is there (not necessarily the same command), or
// say that it failed. An answer is checked by solving the rod again on the command as the
// board makes it; the success rate is measured by bench_ik (docs/ik.md).
void cosseratRoundTrips(CosseratCommand command, Mapping mapping, int targets, int* solved) {
  const RobotDescription& robot = endo();
  IkOptions options;
  options.constraints.mapping = mapping;
  const mechanics::CosseratOptions rod = ikCosseratOptions();
  IkSolver solver = makeCosseratSolver(robot, command, rod, options);
  std::mt19937 rng(21);
  *solved = 0;
  for (int t = 0; t < targets; ++t) {
    const Pose truth = feasiblePose(rng, robot.core, options.constraints);
    const mechanics::CosseratResult r = rodTip(robot, mapping, truth, rod);
    ASSERT_TRUE(r.ok()) << r.message;
    if (!aboveBase(r)) {  // sags below the base: not a target the robot may reach
      --t;
      continue;
    }
    const Eigen::Vector3d target = r.frames.tip.translation();
    solver.reset();
    const IkResult ik = solver.solve({target, std::nullopt});
    if (!ik.ok()) {
      EXPECT_FALSE(ik.message.empty());
      continue;
    }
    ++*solved;
    // The answer, independently: the servo commands it reports, through the rod.
    TendonPulls made{};
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
        made.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo,
                                                 ik.report.servos.servo[i][k].angle_deg);
    const mechanics::CosseratResult check = mechanics::solveDisplacements(robot, made, rod);
    ASSERT_TRUE(check.ok());
    EXPECT_LT((check.frames.tip.translation() - target).norm(), 0.05)
        << "target " << target.transpose();
    EXPECT_EQ(ik.report.over_limit, 0);
  }
}

TEST(CosseratRoundTrip, ConfigurationThroughTheCcMapping) {
  int solved = 0;
  cosseratRoundTrips(CosseratCommand::kConfiguration, Mapping::kConstantCurvature, 4, &solved);
  EXPECT_GE(solved, 3);
}

}  // namespace
}  // namespace endo::host::ik
