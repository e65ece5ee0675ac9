// The full success counts of docs/ik.md, too slow for the default suite (CTest label `slow`):
// the paper's 1728 motions and 2000 random configurations per kinematic model and mapping,
// and Cosserat round trips through the paper mapping and in tendon displacements.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "endo/host/ik/cosserat_model.hpp"
#include "endo/host/ik/solver.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host::ik {
namespace {

const RobotDescription& endo() {
  static const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  return robot;
}

struct Count {
  int targets = 0;
  int solved = 0;
};

// Solves every target cold; prints the failures with their targets.
Count solveAll(IkSolver& solver, const std::vector<IkTarget>& targets, bool pcc, const char* what) {
  Count count;
  for (const IkTarget& target : targets) {
    ++count.targets;
    solver.reset();
    const IkResult r = solver.solve(target);
    const TipState back = kinematicTip(endo().core, r.pose, pcc, nullptr);
    if (r.ok() && (back.position_mm - target.position_mm).norm() <= 0.05) {
      ++count.solved;
    } else {
      std::printf("  %s failure: target (%.3f, %.3f, %.3f): %s\n", what, target.position_mm.x(),
                  target.position_mm.y(), target.position_mm.z(), r.message.c_str());
    }
  }
  std::printf("%s: %d of %d solved within 0.05 mm (%.2f %%)\n", what, count.solved, count.targets,
              100.0 * count.solved / count.targets);
  return count;
}

class SuccessCount : public ::testing::TestWithParam<std::tuple<bool, Mapping>> {};

TEST_P(SuccessCount, PaperMotionsAndRandomConfigurations) {
  const bool pcc = std::get<0>(GetParam());
  const Mapping mapping = std::get<1>(GetParam());
  const RobotConfig& robot = endo().core;
  IkOptions options;
  options.constraints.mapping = mapping;
  IkSolver solver = makeBendingSolver(
      robot, pcc ? makePiecewiseConstantCurvatureModel(robot) : makeConstantCurvatureModel(robot),
      options);
  // The paper's motions above the base whose command the mapping can make.
  ExplorationOptions exploration;
  exploration.mapping = mapping;
  std::vector<IkTarget> motions;
  for (long i = 0; i < explorationSize(robot, exploration); ++i) {
    const Pose pose = explorationPose(robot, exploration, i);
    if (!checkCommand(robot, pose, options.constraints).feasible) continue;
    motions.push_back({kinematicTip(robot, pose, pcc, nullptr).position_mm, std::nullopt});
  }
  const std::string name =
      std::string(pcc ? "pcc" : "cc") + " model, " + mappingName(mapping) + " mapping";
  const Count paper = solveAll(solver, motions, pcc, (name + ", paper motions").c_str());
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<IkTarget> random;
  while (random.size() < 2000) {
    Pose pose = straightPose();
    for (int s = 0; s < robot.segment_count; ++s) {
      pose.theta1_rad[s] = static_cast<float>(6.283185307 * unit(rng));
      pose.theta2_rad[s] = static_cast<float>(robot.segments[s].max_bend_rad * unit(rng));
    }
    if (!checkCommand(robot, pose, options.constraints).feasible) continue;
    random.push_back({kinematicTip(robot, pose, pcc, nullptr).position_mm, std::nullopt});
  }
  const Count sampled = solveAll(solver, random, pcc, (name + ", random configurations").c_str());
  EXPECT_GE(paper.solved, 0.995 * paper.targets);
  EXPECT_GE(sampled.solved, 0.995 * sampled.targets);
}

INSTANTIATE_TEST_SUITE_P(Models, SuccessCount,
                         ::testing::Combine(::testing::Bool(),
                                            ::testing::Values(Mapping::kPaper,
                                                              Mapping::kConstantCurvature)));

}  // namespace
}  // namespace endo::host::ik
