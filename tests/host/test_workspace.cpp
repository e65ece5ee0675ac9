// The paper's workspace protocol and the design report.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

#include "endo/host/design.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host {
namespace {

constexpr double kPi = 3.14159265358979323846;

const RobotDescription& endo() {
  static const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  return robot;
}

TEST(Workspace, ProtocolComposes1728MotionsNestedBaseOutermost) {
  const ExplorationOptions options;
  ASSERT_EQ(explorationSize(endo().core, options), 1728);
  // index 0: every segment at direction 0, bend 1/3 of 90 = 30 deg
  Pose first = explorationPose(endo().core, options, 0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(first.theta1_rad[i], 0, 1e-6);
    EXPECT_NEAR(first.theta2_rad[i], 30 * kPi / 180, 1e-6);
  }
  // index 1: only the last (tip) segment moved, to bend 2/3 = 60 deg
  Pose second = explorationPose(endo().core, options, 1);
  EXPECT_NEAR(second.theta2_rad[2], 60 * kPi / 180, 1e-6);
  EXPECT_NEAR(second.theta2_rad[0], 30 * kPi / 180, 1e-6);
  // index 144 = 12^2: the base segment takes its second state
  Pose base_moved = explorationPose(endo().core, options, 144);
  EXPECT_NEAR(base_moved.theta2_rad[0], 60 * kPi / 180, 1e-6);
  EXPECT_NEAR(base_moved.theta2_rad[1], 30 * kPi / 180, 1e-6);
  // every one of the 1728 configurations is distinct
  std::set<std::vector<int>> seen;
  for (long n = 0; n < 1728; ++n) {
    Pose p = explorationPose(endo().core, options, n);
    std::vector<int> key;
    for (int i = 0; i < 3; ++i) {
      key.push_back(static_cast<int>(std::lround(p.theta1_rad[i] * 180 / kPi)));
      key.push_back(static_cast<int>(std::lround(p.theta2_rad[i] * 180 / kPi)));
    }
    seen.insert(key);
  }
  EXPECT_EQ(seen.size(), 1728u);
}

TEST(Workspace, NothingBelowTheBasePlaneIsKept) {
  const ExplorationOptions options;
  WorkspaceStats counted;
  const auto kept = exploreWorkspace(endo(), options, &counted);
  const WorkspaceStats stats = summarize(endo(), kept, 1728);
  EXPECT_EQ(stats.composed, 1728);
  EXPECT_EQ(stats.reached + stats.skipped_below_base, 1728);
  EXPECT_EQ(counted.skipped_below_base, stats.skipped_below_base);
  EXPECT_GT(stats.skipped_below_base, 0);  // 3 x 90 deg the same way curls below the base
  EXPECT_GT(stats.reached, 1000);
  // The rule's tolerance: 1e-5 of the spine (base_plane.h), for float rounding of the pose.
  const double tolerance_mm = 1.5e-3;
  for (const WorkspaceSample& s : kept) {
    ASSERT_FALSE(s.below_base);
    ASSERT_GE(s.min_z_mm, -tolerance_mm);
    for (const Eigen::Vector3d& p : backbonePolyline(endo().core, s.pose, 16))
      ASSERT_GE(p.z(), -tolerance_mm);
    ASSERT_LE(s.tip_mm.norm(), 150.0 + 1e-9);
  }
  // The core's float rule agrees with the host's double backbone on every motion, kept or not.
  for (long i = 0; i < 1728; ++i) {
    const Pose pose = explorationPose(endo().core, options, i);
    double lowest = 0;
    for (const Eigen::Vector3d& p : backbonePolyline(endo().core, pose, 16)) {
      lowest = std::min(lowest, p.z());
    }
    const WorkspaceSample sample = evaluatePose(endo(), pose, options, nullptr);
    ASSERT_NEAR(sample.min_z_mm, lowest, 1e-4) << "motion " << i;
    ASSERT_EQ(sample.below_base, lowest < -tolerance_mm) << "motion " << i;
  }
  // Three 60 deg bends towards 0 deg (motion 157 = 1 * 144 + 1 * 12 + 1) end on z = 0: they
  // touch the base and are kept (float rounding alone put them 2-8e-6 mm below it).
  const Pose touching = explorationPose(endo().core, options, 157);
  EXPECT_NEAR(touching.theta2_rad[2], 60 * kPi / 180, 1e-6);
  const WorkspaceSample touch = evaluatePose(endo(), touching, options, nullptr);
  EXPECT_FALSE(touch.below_base);
  EXPECT_NEAR(touch.tip_mm.z(), 0.0, 1e-4);
  // Hemispherical: symmetric in +-X and +-Y, above the base, within the spine's length.
  EXPECT_NEAR(stats.max_mm.x(), -stats.min_mm.x(), 1e-4);  // poses are float
  EXPECT_NEAR(stats.max_mm.y(), -stats.min_mm.y(), 1e-4);
  EXPECT_NEAR(stats.max_mm.x(), stats.max_mm.y(), 1e-4);
  EXPECT_GE(stats.min_mm.z(), -tolerance_mm);  // touching motions end on z = 0
  EXPECT_LE(stats.max_reach_mm, 150.0);
  EXPECT_GT(stats.max_radial_mm, 75.0);
}

TEST(Workspace, MappingDecidesServoCommandsNotTheCcTip) {
  ExplorationOptions paper, cc;
  cc.mapping = Mapping::kConstantCurvature;
  const Pose pose = explorationPose(endo().core, paper, 500);
  const WorkspaceSample a = evaluatePose(endo(), pose, paper);
  const WorkspaceSample b = evaluatePose(endo(), pose, cc);
  EXPECT_NEAR((a.tip_mm - b.tip_mm).norm(), 0, 1e-12);
  bool differ = false;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k)
      differ |= std::fabs(a.servos.servo[i][k].angle_deg - b.servos.servo[i][k].angle_deg) > 0.1f;
  EXPECT_TRUE(differ);
}

TEST(Workspace, DenserSampling) {
  ExplorationOptions options;
  options.directions = 8;
  options.bends = 2;
  EXPECT_EQ(explorationSize(endo().core, options), 16 * 16 * 16);
  const Pose p = explorationPose(endo().core, options, 2);  // tip segment: direction 1 of 8, bend 1
  EXPECT_NEAR(p.theta1_rad[2], 45 * kPi / 180, 1e-6);
  EXPECT_NEAR(p.theta2_rad[2], 45 * kPi / 180, 1e-6);
}

TEST(Workspace, CsvHasOneRowPerSampleAndTheHeader) {
  const ExplorationOptions options;
  const auto kept = exploreWorkspace(endo(), options, nullptr);
  const std::string path = ::testing::TempDir() + "/ws.csv";
  writeWorkspaceCsv(endo().core, kept, path);
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("index,theta1_0_deg,theta2_0_deg", 0), 0u);
  EXPECT_NE(header.find("tip_x_mm,tip_y_mm,tip_z_mm"), std::string::npos);
  EXPECT_NE(header.find("servo_ch11_deg"), std::string::npos);
  size_t rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, kept.size());
  EXPECT_THROW(writeWorkspaceCsv(endo().core, kept, "/nonexistent/dir/ws.csv"), std::runtime_error);
}

TEST(Design, PulleysBomAndServoRanges) {
  const DesignReport report = computeDesign(endo());
  ASSERT_EQ(report.segments.size(), 3u);
  // The pulls are whole micrometres (S = 17208 um): the radii follow them within 1 um.
  EXPECT_NEAR(report.segments[0].pulley_radius_mm, 5.477410, 1e-3);
  EXPECT_NEAR(report.segments[2].pulley_radius_mm, 16.432230, 1e-3);
  EXPECT_NEAR(report.segments[2].cumulative_pull_mm, 3 * 17.207791, 1e-3);
  EXPECT_NEAR(report.bom_total, 100.74, 1e-9);
  EXPECT_DOUBLE_EQ(report.segments[2].tendon_rest_length_mm, 150.0);
  // Segment 1 exactly uses its full range by eq. (1) and never clamps; the compounding
  // progressive rule makes the distal segments clamp at large bends (see mapping.h).
  EXPECT_NEAR(report.segments[0].paper.max_deg, 180.0, 1e-2);
  EXPECT_EQ(report.segments[0].paper.clamped_poses, 0);
  EXPECT_GT(report.segments[2].paper.clamped_poses, 0);
  EXPECT_NEAR(report.segments[0].paper.min_deg, 0.0, 1e-6);
  // The paper's mapping only pulls: nothing is released past a servo's zero.
  for (const SegmentDesign& s : report.segments) EXPECT_EQ(s.paper.slack_poses, 0);
  // The CC mapping lets the far-side tendons out: at the servo's zero they go slack. That is
  // counted as slack, not as a limit clamp (it used to be "1800 of 1801 clamped").
  for (const SegmentDesign& s : report.segments) {
    EXPECT_GT(s.cc.slack_poses, report.sweep_poses / 2);
    EXPECT_LT(s.cc.clamped_poses, s.cc.slack_poses);
  }
}

}  // namespace
}  // namespace endo::host
