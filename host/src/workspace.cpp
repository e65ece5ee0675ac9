#include "endo/host/workspace.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "endo/core/angles.h"
#include "endo/core/base_plane.h"
#include "endo/host/hull.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/pcc.hpp"

namespace endo::host {

namespace {}  // namespace

long explorationSize(const RobotConfig& robot, const ExplorationOptions& options) {
  long n = 1;
  for (int i = 0; i < robot.segment_count; ++i)
    n *= static_cast<long>(options.directions) * options.bends;
  return n;
}

Pose explorationPose(const RobotConfig& robot, const ExplorationOptions& options, long index) {
  Pose pose = straightPose();
  const long states = static_cast<long>(options.directions) * options.bends;
  // The last segment varies fastest: index = sum state_i * states^(n-1-i).
  for (int i = robot.segment_count - 1; i >= 0; --i) {
    const long state = index % states;
    index /= states;
    const long direction = state / options.bends;
    const long bend = state % options.bends + 1;
    pose.theta1_rad[i] =
        static_cast<float>(2.0 * kPi * static_cast<double>(direction) / options.directions);
    pose.theta2_rad[i] = static_cast<float>(robot.segments[i].max_bend_rad *
                                            static_cast<double>(bend) / options.bends);
  }
  return pose;
}

const char* shapeModelName(ShapeModel model) {
  switch (model) {
    case ShapeModel::kPiecewiseConstantCurvature:
      return "pcc";
    case ShapeModel::kCosserat:
      return "cosserat";
    default:
      return "cc";
  }
}

WorkspaceSample evaluatePose(const RobotDescription& robot, const Pose& pose,
                             const ExplorationOptions& options,
                             mechanics::CosseratWarmStart* warm) {
  const RobotConfig& core = robot.core;
  WorkspaceSample sample;
  sample.pose = pose;
  const Frame cc_tip = tipFrame(core, pose);
  sample.cc_tip_mm = cc_tip.translation();
  // The protocol's restriction applies to the commanded configuration: a motion whose
  // commanded spine crosses the base plane is never sent. The rule is the core's, the same
  // the WorkspaceExploration sketch runs on the board.
  float length_mm[kMaxSegments];
  for (int i = 0; i < core.segment_count; ++i) length_mm[i] = segmentLength_mm(core.segments[i]);
  float lowest_z_mm = 0;
  sample.below_base = crossesBasePlane(core.segment_count, length_mm, pose, &lowest_z_mm);
  sample.min_z_mm = lowest_z_mm;
  TendonPulls pulls{};
  tendonPulls(options.mapping, core, pose, pulls);
  pullsToServoTargets(core, pulls, sample.servos);

  Frame tip = cc_tip;
  if (options.model == ShapeModel::kPiecewiseConstantCurvature) {
    tip = mechanics::pccTipFrame(core, pose);
  } else if (options.model == ShapeModel::kCosserat && !sample.below_base) {
    // What the servos really set: the pull of each clamped servo angle.
    TendonPulls achieved{};
    for (int i = 0; i < core.segment_count; ++i) {
      for (int k = 0; k < core.segments[i].tendon_count; ++k) {
        achieved.pull_mm[i][k] = servoAngleToPull_mm(core.segments[i].tendons[k].servo,
                                                     sample.servos.servo[i][k].angle_deg);
      }
    }
    mechanics::CosseratOptions solve_options = options.cosserat;
    solve_options.record_samples = false;
    const mechanics::CosseratResult result =
        mechanics::solveDisplacements(robot, achieved, solve_options, warm);
    sample.solved = result.ok();
    sample.iterations = result.iterations;
    if (!result.ok())
      sample.solve_message =
          std::string(mechanics::solveStatusName(result.status)) + ": " + result.message;
    if (result.ok()) tip = result.frames.tip;
  }
  sample.tip_mm = tip.translation();
  sample.tip_axis = tip.linear().col(2);
  return sample;
}

std::vector<WorkspaceSample> exploreWorkspace(const RobotDescription& robot,
                                              const ExplorationOptions& options,
                                              WorkspaceStats* stats, const Progress& progress) {
  if (options.directions < 1 || options.bends < 1) {
    throw std::invalid_argument("exploration needs at least 1 direction and 1 bend per segment");
  }
  const long total = explorationSize(robot.core, options);
  std::vector<WorkspaceSample> kept;
  kept.reserve(static_cast<size_t>(total));
  int skipped = 0;
  int failed = 0;
  std::string first_failure;
  mechanics::CosseratWarmStart warm;
  for (long i = 0; i < total; ++i) {
    WorkspaceSample sample =
        evaluatePose(robot, explorationPose(robot.core, options, i), options, &warm);
    sample.index = static_cast<int>(i);
    if (sample.below_base) {
      ++skipped;
    } else if (!sample.solved) {
      if (failed++ == 0)
        first_failure = "motion " + std::to_string(i) + ": " + sample.solve_message;
    } else {
      kept.push_back(sample);
    }
    if (progress && ((i + 1) % 1000 == 0 || i + 1 == total)) progress(i + 1, total);
  }
  if (stats) {
    stats->skipped_below_base = skipped;
    stats->failed_solves = failed;
    stats->first_failure = first_failure;
  }
  return kept;
}

void writeWorkspaceCsv(const RobotConfig& robot, const std::vector<WorkspaceSample>& samples,
                       const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << "index";
  for (int i = 0; i < robot.segment_count; ++i)
    out << ",theta1_" << i << "_deg,theta2_" << i << "_deg";
  out << ",tip_x_mm,tip_y_mm,tip_z_mm,axis_x,axis_y,axis_z,min_z_mm,clamped_servos";
  for (int i = 0; i < robot.segment_count; ++i) {
    for (int k = 0; k < robot.segments[i].tendon_count; ++k) {
      out << ",servo_ch" << int(robot.segments[i].tendons[k].servo.channel) << "_deg";
    }
  }
  out << "\n";
  out.setf(std::ios::fixed);
  for (const WorkspaceSample& s : samples) {
    out.precision(3);
    out << s.index;
    for (int i = 0; i < robot.segment_count; ++i) {
      out << "," << s.pose.theta1_rad[i] * kDegPerRad << "," << s.pose.theta2_rad[i] * kDegPerRad;
    }
    out << "," << s.tip_mm.x() << "," << s.tip_mm.y() << "," << s.tip_mm.z();
    out.precision(5);
    out << "," << s.tip_axis.x() << "," << s.tip_axis.y() << "," << s.tip_axis.z();
    out.precision(3);
    out << "," << s.min_z_mm << "," << int(s.servos.clamped_count);
    for (int i = 0; i < robot.segment_count; ++i) {
      for (int k = 0; k < robot.segments[i].tendon_count; ++k)
        out << "," << s.servos.servo[i][k].angle_deg;
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace endo::host

namespace endo::host {

WorkspaceStats summarize(const RobotDescription& robot, const std::vector<WorkspaceSample>& kept,
                         long composed, int failed_solves) {
  WorkspaceStats stats;
  stats.composed = static_cast<int>(composed);
  stats.reached = static_cast<int>(kept.size());
  stats.failed_solves = failed_solves;
  stats.skipped_below_base =
      static_cast<int>(composed - static_cast<long>(kept.size())) - failed_solves;
  stats.spine_length_mm = robot.spineLength_mm();
  if (kept.empty()) return stats;
  stats.min_mm = stats.max_mm = kept.front().tip_mm;
  stats.min_reach_mm = kept.front().tip_mm.norm();
  for (const WorkspaceSample& s : kept) {
    stats.min_mm = stats.min_mm.cwiseMin(s.tip_mm);
    stats.max_mm = stats.max_mm.cwiseMax(s.tip_mm);
    stats.max_reach_mm = std::max(stats.max_reach_mm, s.tip_mm.norm());
    stats.min_reach_mm = std::min(stats.min_reach_mm, s.tip_mm.norm());
    stats.max_radial_mm = std::max(stats.max_radial_mm, s.tip_mm.head<2>().norm());
    if (s.servos.clamped_count > 0) ++stats.clamped_motions;
    const double deviation = (s.tip_mm - s.cc_tip_mm).norm();
    stats.mean_deviation_from_cc_mm += deviation / static_cast<double>(kept.size());
    stats.max_deviation_from_cc_mm = std::max(stats.max_deviation_from_cc_mm, deviation);
  }
  std::vector<Eigen::Vector3d> tips;
  tips.reserve(kept.size());
  for (const WorkspaceSample& s : kept) tips.push_back(s.tip_mm);
  stats.hull_volume_mm3 = convexHull(tips).volume_mm3;
  return stats;
}

}  // namespace endo::host

namespace endo::host {

WorkspaceStats summarize(const RobotDescription& robot, const std::vector<WorkspaceSample>& kept,
                         long composed, const WorkspaceStats& counted) {
  WorkspaceStats stats = summarize(robot, kept, composed, counted.failed_solves);
  stats.first_failure = counted.first_failure;
  return stats;
}

}  // namespace endo::host
