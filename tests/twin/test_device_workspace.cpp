// End to end: `endo workspace --device` against `endo-twin` running the real SerialControl
// firmware behind a pty. The servo state the firmware reports for every motion must be what the
// portable core commands for that pose (endo::tendonPulls + endo::pullsToServoTargets on the
// robot file), the CSVs must hold one row per commanded motion, and the figure must exist.
// Also: a missing port and a twin that dies mid-run end with the documented exit codes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "endo/core/actuation.h"
#include "endo/core/mapping.h"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"
#include "firmware_image.hpp"
#include "twin_device.hpp"

namespace {

using endo::twin::test::column;
using endo::twin::test::exists;
using endo::twin::test::firmwareElf;
using endo::twin::test::kEndo;
using endo::twin::test::readCsv;
using endo::twin::test::shell;

/// endo-twin with the SerialControl firmware behind a pty link in a fresh folder.
class DeviceWorkspace : public endo::twin::test::TwinDeviceTest {};

}  // namespace

TEST_F(DeviceWorkspace, ReportedServosAreTheCoresTargetsForEveryMotion) {
  const long kMotions = 24;
  const std::string out = dir + "/ws";
  ASSERT_EQ(shell(kEndo + " workspace --device " + link + " --limit " + std::to_string(kMotions) +
                  " --out " + out + " > " + dir + "/stdout.txt 2> " + dir + "/stderr.txt"),
            0)
      << std::ifstream(dir + "/stderr.txt").rdbuf();

  const endo::host::RobotDescription desc =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  const endo::RobotConfig& robot = desc.core;
  const endo::Mapping mapping =
      desc.default_mapping == "cc" ? endo::Mapping::kConstantCurvature : endo::Mapping::kPaper;
  // The motions the offline exploration keeps among the first kMotions: those must be the rows.
  endo::host::ExplorationOptions options;
  options.mapping = mapping;
  std::vector<int> expected_indices;
  for (long i = 0; i < kMotions; ++i) {
    const auto sample =
        endo::host::evaluatePose(desc, endo::host::explorationPose(robot, options, i), options);
    if (!sample.below_base) expected_indices.push_back(static_cast<int>(i));
  }
  ASSERT_FALSE(expected_indices.empty());

  const auto log = readCsv(out + "/device.csv");
  const auto ws = readCsv(out + "/workspace.csv");
  ASSERT_EQ(log.size(), expected_indices.size() + 1);
  ASSERT_EQ(ws.size(), expected_indices.size() + 1);
  const auto& header = log[0];
  int checked_servos = 0;
  for (size_t r = 1; r < log.size(); ++r) {
    const auto& row = log[r];
    ASSERT_EQ(row.size(), header.size());
    EXPECT_EQ(std::stoi(row[0]), expected_indices[r - 1]);
    EXPECT_EQ(ws[r][0], row[0]);
    endo::Pose pose{};
    for (int i = 0; i < robot.segment_count; ++i) {
      const std::string n = std::to_string(i);  // columns count segments from 0
      pose.theta1_rad[i] =
          static_cast<float>(std::stod(row[column(header, "theta1_" + n + "_deg")]) * M_PI / 180);
      pose.theta2_rad[i] =
          static_cast<float>(std::stod(row[column(header, "theta2_" + n + "_deg")]) * M_PI / 180);
    }
    endo::TendonPulls pulls{};
    ASSERT_EQ(endo::tendonPulls(mapping, robot, pose, pulls), endo::MappingStatus::kOk);
    endo::ServoTargets targets{};
    endo::pullsToServoTargets(robot, pulls, targets);
    EXPECT_EQ(std::stoi(row[column(header, "clamped_reported")]), int(targets.clamped_count))
        << "row " << r;
    for (int i = 0; i < robot.segment_count; ++i) {
      for (int k = 0; k < robot.segments[i].tendon_count; ++k) {
        const endo::ServoConfig& servo = robot.segments[i].tendons[k].servo;
        const std::string ch = "ch" + std::to_string(servo.channel);
        const int ticks = std::stoi(row[column(header, ch + "_ticks")]);
        const double angle = std::stod(row[column(header, ch + "_angle_deg")]);
        // One tick of the PCA9685 in servo degrees: the protocol prints two decimals.
        const double tick_deg = endo::ticksToServoAngle_deg(servo, robot.pca9685, 2001) -
                                endo::ticksToServoAngle_deg(servo, robot.pca9685, 2000);
        EXPECT_LE(std::abs(ticks - int(targets.servo[i][k].ticks)), 1) << "row " << r << " " << ch;
        EXPECT_NEAR(angle, targets.servo[i][k].angle_deg, std::abs(tick_deg))
            << "row " << r << " " << ch;
        ++checked_servos;
      }
    }
  }
  EXPECT_EQ(checked_servos, static_cast<int>(expected_indices.size()) * 12);
  struct stat st;
  ASSERT_EQ(stat((out + "/workspace.png").c_str(), &st), 0);
  EXPECT_GT(st.st_size, 1000);
}

TEST_F(DeviceWorkspace, MissingPortExitsFive) {
  EXPECT_EQ(shell(kEndo + " workspace --device " + dir + "/no-such-port --limit 2 --out " + dir +
                  "/ws 2>/dev/null >/dev/null"),
            5);
}

TEST_F(DeviceWorkspace, TwinDyingMidRunIsADisconnection) {
  // The full exploration takes minutes; the twin is stopped once the first 24 motions are done.
  const std::string err_path = dir + "/stderr.txt";
  std::thread killer([this, err_path] {
    for (int i = 0; i < 1200; ++i) {
      std::stringstream err;
      err << std::ifstream(err_path).rdbuf();
      if (err.str().find("24 / 1728") != std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid, SIGTERM);
  });
  const int rc = shell(kEndo + " workspace --device " + link + " --out " + dir +
                       "/ws > /dev/null 2> " + err_path);
  killer.join();
  waitpid(pid, nullptr, 0);
  pid = -1;
  EXPECT_EQ(rc, 3) << std::ifstream(err_path).rdbuf();
  EXPECT_FALSE(exists(dir + "/ws/device.csv"));
}

TEST_F(DeviceWorkspace, AnErrorReplyStopsTheRunWithExitOne) {
  // 1000 deg/s is over the MG996R's no-load speed: the firmware answers `error: out of range`.
  const int rc = shell(kEndo + " workspace --device " + link + " --limit 2 --speed 1000 --out " +
                       dir + "/ws > /dev/null 2> " + dir + "/stderr.txt");
  std::stringstream err;
  err << std::ifstream(dir + "/stderr.txt").rdbuf();
  EXPECT_EQ(rc, 1) << err.str();
  EXPECT_NE(err.str().find("speed 1000` answered error: out of range"), std::string::npos)
      << err.str();
}
