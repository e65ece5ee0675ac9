#include "endo/host/design.hpp"

#include <algorithm>

#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/core/mapping.h"
#include "endo/core/pulley.h"
#include "endo/host/workspace.hpp"

namespace endo::host {

namespace {

// Folds one pose's servo angles into each segment's range. A clamped angle is a slack release
// when the mapping asked for a negative pull (letting the tendon out past the servo's zero:
// the tendon just goes slack, as the CC mapping's far side does) and a limit clamp when it
// asked for a pull the servo cannot reach.
void accumulate(const RobotConfig& robot, Mapping mapping, const Pose& pose,
                std::vector<ServoUse>& use, bool first) {
  TendonPulls pulls{};
  tendonPulls(mapping, robot, pose, pulls);
  for (int i = 0; i < robot.segment_count; ++i) {
    bool clamped = false, slack = false;
    for (int k = 0; k < robot.segments[i].tendon_count; ++k) {
      const ServoConfig& servo = robot.segments[i].tendons[k].servo;
      float angle = static_cast<float>(pullToServoAngle_deg(servo, pulls.pull_mm[i][k]));
      if (clampServoAngle(servo, angle) != kWithinLimits) {
        (pulls.pull_mm[i][k] < 0 ? slack : clamped) = true;
      }
      if (first && k == 0) {
        use[i].min_deg = use[i].max_deg = angle;
      }
      use[i].min_deg = std::min<double>(use[i].min_deg, angle);
      use[i].max_deg = std::max<double>(use[i].max_deg, angle);
    }
    if (clamped) ++use[i].clamped_poses;
    if (slack) ++use[i].slack_poses;
  }
}
}  // namespace

DesignReport computeDesign(const RobotDescription& robot) {
  DesignReport report;
  const RobotConfig& core = robot.core;
  report.spine_length_mm = robot.spineLength_mm();
  double cumulative = 0;
  double rest = 0;
  for (int i = 0; i < core.segment_count; ++i) {
    SegmentDesign s;
    const SegmentConfig& seg = core.segments[i];
    s.length_mm = segmentLength_mm(seg);
    s.max_bend_deg = seg.max_bend_rad * kDegPerRad;
    s.max_pull_mm = segmentMaxPull_mm(seg);
    cumulative += s.max_pull_mm;
    s.cumulative_pull_mm = cumulative;
    s.pulley_radius_mm = seg.tendons[0].servo.pulley_radius_mm;
    s.pulley_derived = robot.pulley_radius_derived[i];
    rest += s.length_mm;
    s.tendon_rest_length_mm = rest;
    report.segments.push_back(s);
  }

  std::vector<ServoUse> paper(core.segment_count), cc(core.segment_count);
  std::vector<Pose> sweep;
  for (int step = 0; step < 72; ++step) {
    Pose pose = straightPose();
    for (int i = 0; i < core.segment_count; ++i) {
      pose.theta1_rad[i] = static_cast<float>(step * 5.0 * kRadPerDeg);
      pose.theta2_rad[i] = core.segments[i].max_bend_rad;
    }
    sweep.push_back(pose);
  }
  const ExplorationOptions grid;
  const long n = explorationSize(core, grid);
  for (long index = 0; index < n; ++index) sweep.push_back(explorationPose(core, grid, index));
  sweep.push_back(straightPose());
  bool first = true;
  for (const Pose& pose : sweep) {
    accumulate(core, Mapping::kPaper, pose, paper, first);
    accumulate(core, Mapping::kConstantCurvature, pose, cc, first);
    first = false;
  }
  for (int i = 0; i < core.segment_count; ++i) {
    report.segments[i].paper = paper[i];
    report.segments[i].cc = cc[i];
  }
  report.sweep_poses = static_cast<int>(sweep.size());
  for (const BomItem& item : robot.bom) report.bom_total += item.cost;
  return report;
}

}  // namespace endo::host
