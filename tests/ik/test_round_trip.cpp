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
