// Telemetry: rows parse, columns line up, and the pulls -> pose estimate inverts the core's
// exact constant-curvature mapping (so the streamed tip is the host library's tip).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "endo/core/actuation.h"
#include "endo/core/mapping.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/twin/telemetry.hpp"

using namespace endo::twin;

namespace {
TwinOptions endoOptions() {
  TwinOptions o;
  o.firmware_elf = std::string(ENDO_TWIN_SKETCH_DIR) + "/twin_probe/twin_probe.elf";
  o.robot = endo::host::loadRobotDescription(endo::host::defaultRobotPath()).core;
  o.have_robot = true;
  return o;
}
size_t columns(const std::string& line) {
  size_t n = 1;
  for (char c : line) n += c == ',';
  return n;
}
}  // namespace

TEST(Telemetry, PoseFromPullsInvertsTheConstantCurvatureMapping) {
  const endo::RobotConfig robot = endoOptions().robot;
  const float poses[][6] = {{0.3f, 0.5f, 1.2f, 0.2f, 0.8f, 0.7f},
                            {0.0f, 0.9f, 3.0f, 0.4f, -2.0f, 1.1f},
                            {2.5f, 0.05f, 0.1f, 0.6f, 1.0f, 0.01f}};
  for (const auto& v : poses) {
    endo::Pose pose = endo::straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = v[2 * i];
      pose.theta2_rad[i] = v[2 * i + 1];
    }
    endo::TendonPulls pulls{};
    ASSERT_EQ(endo::ccTendonPulls(robot, pose, pulls), endo::MappingStatus::kOk);
    const endo::Pose back = poseFromPulls(robot, pulls);
    // The pulls are whole micrometres: +-1 um over a 5.5 mm offset is 2e-4 rad of bend, and
    // the direction of a nearly straight segment (theta2 = 0.01 rad, 55 um of pull) is
    // known to about 1e-2 rad only; the tip moves by less than 0.02 mm (a servo tick pulls
    // 46 um on the smallest pulley).
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(back.theta2_rad[i], pose.theta2_rad[i], 3e-4) << i;
      if (pose.theta2_rad[i] >= 0.1f) {
        EXPECT_NEAR(std::remainder(back.theta1_rad[i] - pose.theta1_rad[i], 2 * M_PI), 0, 1e-3)
            << i;
      }
    }
    const Eigen::Vector3d a = endo::host::tipFrame(robot, pose).translation();
    const Eigen::Vector3d b = endo::host::tipFrame(robot, back).translation();
    EXPECT_LT((a - b).norm(), 0.02);
  }
}

TEST(Telemetry, JsonAndCsvRowsDescribeEveryServo) {
  Twin twin(endoOptions());
  ASSERT_TRUE(twin.runUntilOutput("ready\r\n", 500000));
  StreamOptions so;
  so.pulls = true;
  so.tip = true;
  const nlohmann::json row = nlohmann::json::parse(streamRow(twin, so));
  EXPECT_NEAR(row["t_s"].get<double>(), twin.time_s(), 1e-4);
  EXPECT_EQ(row["deg"].size(), 13u);
  EXPECT_EQ(row["pull_mm"].size(), 12u);
  EXPECT_TRUE(row["deg"].contains("gripper"));
  // Servos at their zero: straight spine, tip on the axis at the spine's length.
  const double length =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath()).spineLength_mm();
  EXPECT_NEAR(row["tip_mm"][0].get<double>(), 0, 1e-3);
  EXPECT_NEAR(row["tip_mm"][2].get<double>(), length, 1e-3);

  so.format = StreamFormat::kCsv;
  const std::string header = streamHeader(twin, so);
  const std::string csv = streamRow(twin, so);
  EXPECT_EQ(columns(header), 1u + 13 + 13 + 12 + 3);
  EXPECT_EQ(columns(header), columns(csv));
  EXPECT_EQ(header.rfind("t_s,s0t0_deg", 0), 0u);
}
