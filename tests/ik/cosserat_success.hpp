// Success counts of Cosserat IK on targets from the Cosserat-reachable workspace: the tips the
// rod model predicts (gravity on, the default ENDO) for commands the servos can make. Shared
// by the default suite (tests/ik, a small sample) and the full counts (tests/ik_slow).
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "endo/host/ik/cosserat_model.hpp"
#include "endo/host/ik/solver.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host::ik::testing {

/// The pulls the servos make of a configuration through a mapping (clamped, rounded angles).
inline TendonPulls madePulls(const RobotDescription& robot, Mapping mapping, const Pose& pose) {
  TendonPulls pulls{}, made{};
  tendonPulls(mapping, robot.core, pose, pulls);
  ServoTargets servos{};
  pullsToServoTargets(robot.core, pulls, servos);
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
      made.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo,
                                               servos.servo[i][k].angle_deg);
  return made;
}

/// The pulls of the servo commands an IK answer reports.
inline TendonPulls answerPulls(const RobotDescription& robot, const IkResult& r) {
  TendonPulls made{};
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
      made.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo,
                                               r.report.servos.servo[i][k].angle_deg);
  return made;
}

/// A reachable target: the rod's tip for the pulls (none if the rod fails or dips below the
/// base plane: not a target the robot may reach).
inline bool rodTarget(const RobotDescription& robot, const TendonPulls& pulls,
                      Eigen::Vector3d& target) {
  const mechanics::CosseratResult r =
      mechanics::solveDisplacements(robot, pulls, ikCosseratOptions());
  if (!r.ok()) return false;
  for (const mechanics::BackboneSample& s : r.samples)
    if (s.position_mm.z() < 0) return false;
  target = r.frames.tip.translation();
  return true;
}

/// Targets: `random` tips of random feasible configurations through `mapping`, then every
/// `stride`-th of the paper's 1728 motions the mapping can command (stride 0: none).
inline std::vector<Eigen::Vector3d> cosseratTargets(const RobotDescription& robot, Mapping mapping,
                                                    int random, int stride, unsigned seed) {
  std::vector<Eigen::Vector3d> targets;
  ConstraintOptions rules;
  rules.mapping = mapping;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  while (static_cast<int>(targets.size()) < random) {
    Pose pose = straightPose();
    for (int i = 0; i < robot.segmentCount(); ++i) {
      pose.theta1_rad[i] = static_cast<float>(6.283185307 * unit(rng));
      pose.theta2_rad[i] = static_cast<float>(robot.core.segments[i].max_bend_rad * unit(rng));
    }
    if (!checkCommand(robot.core, pose, rules).feasible) continue;
    Eigen::Vector3d t;
    if (rodTarget(robot, madePulls(robot, mapping, pose), t)) targets.push_back(t);
  }
  if (stride > 0) {
    ExplorationOptions exploration;
    exploration.mapping = mapping;
    for (long i = 0; i < explorationSize(robot.core, exploration); i += stride) {
      const Pose pose = explorationPose(robot.core, exploration, i);
      if (!checkCommand(robot.core, pose, rules).feasible) continue;
      Eigen::Vector3d t;
      if (rodTarget(robot, madePulls(robot, mapping, pose), t)) targets.push_back(t);
    }
  }
  return targets;
}

struct SuccessCount {
  int targets = 0;
  int solved = 0;
  double seconds = 0;
};

/**
 * Solves every target cold with Cosserat IK in a command space, checks each answer
 * independently (its servo commands through the rod again, within 0.05 mm, no servo over its
 * limit) and prints the failures with their targets and the rate.
 */
inline SuccessCount cosseratSuccess(const RobotDescription& robot, CosseratCommand command,
                                    Mapping mapping, const std::vector<Eigen::Vector3d>& targets,
                                    const std::string& what) {
  IkOptions options;
  options.constraints.mapping = mapping;
  const mechanics::CosseratOptions rod = ikCosseratOptions();
  IkSolver solver = makeCosseratSolver(robot, command, rod, options);
  SuccessCount count;
  const auto begin = std::chrono::steady_clock::now();
  for (const Eigen::Vector3d& target : targets) {
    ++count.targets;
    solver.reset();
    const IkResult ik = solver.solve({target, std::nullopt});
    bool good = ik.ok() && ik.report.over_limit == 0;
    double error = -1;
    if (good) {
      const mechanics::CosseratResult check =
          mechanics::solveDisplacements(robot, answerPulls(robot, ik), rod);
      error = check.ok() ? (check.frames.tip.translation() - target).norm() : 1e9;
      good = error <= 0.05;
    }
    if (good) {
      ++count.solved;
    } else {
      std::printf("  %s failure: target (%.3f, %.3f, %.3f): %s (%s, checked error %.3g mm)\n",
                  what.c_str(), target.x(), target.y(), target.z(), ikStatusName(ik.status),
                  ik.message.c_str(), error);
    }
  }
  count.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  std::printf("%s: %d of %d solved within 0.05 mm (%.2f %%), %.1f ms per cold solve\n",
              what.c_str(), count.solved, count.targets, 100.0 * count.solved / count.targets,
              1e3 * count.seconds / count.targets);
  return count;
}

}  // namespace endo::host::ik::testing
