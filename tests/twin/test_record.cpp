// `endo record --device` against `endo-twin` running the real SerialControl firmware: the
// dataset it writes (commands as sent, servo read-back equal to what the portable core
// commands, time stamps, split and label), the command CSV kinds, refusals before anything
// moves, a device lost mid-run (the rows done are kept, complete), and the whole calibration
// loop: record -> synthetic tracker export of a perturbed robot -> merge -> calibrate ->
// evaluate, with the held-out error improving by a stated margin.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "../calibration/synthetic.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/core/mapping.h"
#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/prediction.hpp"
#include "endo/host/robot_description.hpp"
#include "twin_device.hpp"

namespace {

namespace cal = endo::host::calibration;
using endo::twin::test::fileText;
using endo::twin::test::kEndo;
using endo::twin::test::shell;

class Record : public endo::twin::test::TwinDeviceTest {
 protected:
  /// Runs `endo record --device LINK ARGS`; stdout and stderr go to files in dir.
  int record(const std::string& args) {
    return shell(kEndo + " record --device " + link + " " + args + " > " + dir + "/out.txt 2> " +
                 dir + "/err.txt");
  }
  std::string err() const { return fileText(dir + "/err.txt"); }
};

endo::host::RobotDescription endoRobot() {
  return endo::host::loadRobotDescription(endo::host::defaultRobotPath());
}

/// One PCA9685 tick of a servo in degrees (the protocol prints two decimals).
double tickDeg(const endo::RobotConfig& robot, const endo::ServoConfig& servo) {
  return std::abs(endo::ticksToServoAngle_deg(servo, robot.pca9685, 2001) -
                  endo::ticksToServoAngle_deg(servo, robot.pca9685, 2000));
}

}  // namespace

TEST_F(Record, RandomPosesAreRecordedWithTheCoresServoAnglesReadBack) {
  ASSERT_EQ(record("--random 12 --seed 5 --settle-ms 0 --out " + dir + "/rec.csv"), 0) << err();
  const endo::host::RobotDescription robot = endoRobot();
  const cal::Dataset rec = cal::readDataset(dir + "/rec.csv", robot, false);
  ASSERT_EQ(rec.rows.size(), 12u);
  EXPECT_EQ(rec.kind, cal::CommandKind::kPose);
  EXPECT_TRUE(rec.has_readback);
  EXPECT_TRUE(rec.has_time);
  EXPECT_FALSE(rec.has_tip);
  const endo::Mapping mapping =
      robot.default_mapping == "cc" ? endo::Mapping::kConstantCurvature : endo::Mapping::kPaper;
  int checked = 0, test_rows = 0;
  for (size_t r = 0; r < rec.rows.size(); ++r) {
    const cal::Sample& row = rec.rows[r];
    EXPECT_EQ(row.label, "random");
    test_rows += row.split == cal::Split::kTest;
    if (r > 0) {
      EXPECT_GT(row.time_s, rec.rows[r - 1].time_s);
    }
    endo::Pose pose{};
    for (int s = 0; s < robot.segmentCount(); ++s) {
      const double t2 = row.command[2 * s + 1];
      EXPECT_GE(t2, 0);
      EXPECT_LE(t2, robot.core.segments[s].max_bend_rad * endo::kDegPerRad + 1e-9);
      pose.theta1_rad[s] = static_cast<float>(row.command[2 * s] / endo::kDegPerRad);
      pose.theta2_rad[s] = static_cast<float>(t2 / endo::kDegPerRad);
    }
    endo::TendonPulls pulls{};
    ASSERT_EQ(endo::tendonPulls(mapping, robot.core, pose, pulls), endo::MappingStatus::kOk);
    endo::ServoTargets targets{};
    endo::pullsToServoTargets(robot.core, pulls, targets);
    size_t n = 0;
    for (int s = 0; s < robot.segmentCount(); ++s) {
      for (int k = 0; k < robot.core.segments[s].tendon_count; ++k, ++n) {
        const endo::ServoConfig& servo = robot.core.segments[s].tendons[k].servo;
        EXPECT_NEAR(row.readback_deg[n], targets.servo[s][k].angle_deg, tickDeg(robot.core, servo))
            << "row " << r << " segment " << s << " tendon " << k;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 12 * 12);
  // No split asked for: the documented contiguous blocks (4 and 9 of 10) are written.
  EXPECT_GT(test_rows, 0);
  EXPECT_LT(test_rows, 12);
  EXPECT_NE(fileText(dir + "/out.txt").find("rows recorded         12"), std::string::npos);
}

TEST_F(Record, DisplacementCommandsDriveTheServosThroughThePulleys) {
  const endo::host::RobotDescription robot = endoRobot();
  std::string csv;
  for (int s = 0; s < robot.segmentCount(); ++s)
    for (int k = 0; k < robot.core.segments[s].tendon_count; ++k)
      csv += (csv.empty() ? "" : ",") + std::string("pull_mm_") + std::to_string(s) + "_" +
             std::to_string(k);
  csv += ",label\n";
  // Three rows: one tendon of each segment pulled, then a pull past the pulley's limit
  // (clamped, counted), then back to zero.
  const double rows[3][12] = {{2, 0, 0, 0, 0, 3, 0, 0, 0, 0, 4, 0},
                              {60, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1.5},
                              {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}};
  for (const auto& row : rows) {
    for (int i = 0; i < 12; ++i) csv += (i ? "," : "") + std::to_string(row[i]);
    csv += ",single\n";
  }
  std::ofstream(dir + "/commands.csv") << csv;
  ASSERT_EQ(record("--commands " + dir + "/commands.csv --split train --settle-ms 0 --out " + dir +
                   "/rec.csv"),
            0)
      << err();
  const cal::Dataset rec = cal::readDataset(dir + "/rec.csv", robot, false);
  ASSERT_EQ(rec.rows.size(), 3u);
  EXPECT_EQ(rec.kind, cal::CommandKind::kDisplacement);
  for (size_t r = 0; r < 3; ++r) {
    EXPECT_EQ(rec.rows[r].label, "single");
    EXPECT_EQ(rec.rows[r].split, cal::Split::kTrain);
    size_t n = 0;
    for (int s = 0; s < robot.segmentCount(); ++s) {
      for (int k = 0; k < robot.core.segments[s].tendon_count; ++k, ++n) {
        const endo::ServoConfig& servo = robot.core.segments[s].tendons[k].servo;
        EXPECT_DOUBLE_EQ(rec.rows[r].command[n], rows[r][n]);
        float angle = endo::pullToServoAngle_deg(servo, static_cast<float>(rows[r][n]));
        endo::clampServoAngle(servo, angle);
        EXPECT_NEAR(rec.rows[r].readback_deg[n], angle, tickDeg(robot.core, servo))
            << "row " << r << " servo " << int(servo.channel);
      }
    }
  }
  EXPECT_NE(fileText(dir + "/out.txt").find("1 by the host"), std::string::npos)
      << fileText(dir + "/out.txt");
}

TEST_F(Record, BadCommandsAreRefusedBeforeAnythingMoves) {
  std::ofstream(dir + "/poses.csv")
      << "theta1_deg_0,theta2_deg_0,theta1_deg_1,theta2_deg_1,theta1_deg_2,theta2_deg_2\n"
         "0,30,90,30,180,30\n0,30,90,120,180,30\n";
  EXPECT_EQ(record("--commands " + dir + "/poses.csv --out " + dir + "/rec.csv"), 64);
  EXPECT_NE(err().find("poses.csv:3: segment 1: theta2 120 deg is outside 0..90"),
            std::string::npos)
      << err();
  std::ofstream(dir + "/broken.csv") << "theta1_deg_0,theta2_deg_0\n0,x\n";
  EXPECT_EQ(record("--commands " + dir + "/broken.csv --out " + dir + "/rec.csv"), 1);
  EXPECT_NE(err().find("broken.csv:"), std::string::npos) << err();
  EXPECT_FALSE(endo::twin::test::exists(dir + "/rec.csv"));
  EXPECT_EQ(record("--random 2 --commands " + dir + "/poses.csv --out " + dir + "/rec.csv"), 64);
}

TEST_F(Record, ADeviceLostMidRunLeavesACompleteFileOfTheRowsDone) {
  // The paper's motions take minutes; the twin is stopped once 10 rows are done.
  const std::string err_path = dir + "/err.txt";
  std::thread killer([this, err_path] {
    const std::regex done("record: ([0-9]+) / ");
    for (int i = 0; i < 1200; ++i) {
      const std::string text = fileText(err_path);
      int most = 0;
      for (std::sregex_iterator it(text.begin(), text.end(), done), end; it != end; ++it)
        most = std::max(most, std::stoi((*it)[1]));
      if (most >= 10) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    stopTwin();
  });
  const int rc = record("--settle-ms 0 --out " + dir + "/rec.csv");
  killer.join();
  EXPECT_EQ(rc, 3) << err();
  EXPECT_NE(err().find("rec.csv holds the"), std::string::npos) << err();
  const endo::host::RobotDescription robot = endoRobot();
  const cal::Dataset rec = cal::readDataset(dir + "/rec.csv", robot, false);
  EXPECT_GE(rec.rows.size(), 10u);
  EXPECT_LT(rec.rows.size(), 1568u);
  for (const cal::Sample& row : rec.rows) EXPECT_EQ(row.label, "paper");
  EXPECT_FALSE(endo::twin::test::exists(dir + "/rec.csv.part"));
}

namespace {

/// A Motive export (100 Hz, millimetres, one rigid body "tip") of the tip as `endo record`
/// moves it: still at row i's position from `settle_s` before its stamp (arrival, then the
/// settle time) until `after_s` after it (the read-back), then moving to row i + 1's position
/// until that row's arrival; on a tracker clock running `offset_s` ahead of the recording's.
std::string motiveExport(const cal::Dataset& data, double offset_s, double settle_s,
                         double after_s) {
  std::string text =
      "Format Version,1.23,Take Name,loop,Capture Frame Rate,100.000000,Rotation "
      "Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global\n\n"
      ",,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body\n"
      ",,tip,tip,tip,tip,tip,tip,tip\n,,1,1,1,1,1,1,1\n"
      ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position\n"
      "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z\n";
  const double end = data.rows.back().time_s + offset_s + 1.0;
  size_t row = 0;  // the last row whose arrival has passed
  for (int f = 0; f / 100.0 < end; ++f) {
    const double local = f / 100.0 - offset_s;  // recording clock
    while (row + 1 < data.rows.size() && local >= data.rows[row + 1].time_s - settle_s) ++row;
    Eigen::Vector3d p = data.rows[row].tip_mm;
    if (row == 0 && local < data.rows[0].time_s - settle_s) {
      // The first move, from 20 mm above the first row's position (the spine at rest).
      const double a = std::max(0.0, 1.0 - (data.rows[0].time_s - settle_s - local));
      p += (1 - a) * Eigen::Vector3d(0, 0, 20);
    }
    const double leave = data.rows[row].time_s + after_s;
    if (row + 1 < data.rows.size() && local > leave) {
      const double a = (local - leave) / (data.rows[row + 1].time_s - settle_s - leave);
      p = (1 - a) * p + a * data.rows[row + 1].tip_mm;
    }
    char line[160];
    std::snprintf(line, sizeof line, "%d,%.6f,0,0,0,1,%.5f,%.5f,%.5f\n", f, f / 100.0, p.x(), p.y(),
                  p.z());
    text += line;
  }
  return text;
}

double heldOutOffsetRmse(const std::string& json_path) {
  std::ifstream in(json_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  return j.at("models").at(0).at("sets").at("heldout").at("offset").at("rmse_mm").get<double>();
}

}  // namespace

TEST_F(Record, WholeCalibrationLoopThroughTheTwin) {
  // 1. Record 40 random poses on the twin (0.2 s still before each stamp, for the tracker).
  ASSERT_EQ(record("--random 40 --seed 11 --settle-ms 200 --out " + dir + "/rec.csv"), 0) << err();
  const endo::host::RobotDescription nominal = endoRobot();
  const cal::Dataset rec = cal::readDataset(dir + "/rec.csv", nominal, false);
  ASSERT_EQ(rec.rows.size(), 40u);

  // 2. The "real" robot: tendon zero offsets (about 1.5 mm), a base placed and turned in the
  // tracker's frame and a marker offset; the tracker sees its constant-curvature tip of the
  // servo angles read back, plus 0.2 mm of noise per axis.
  const endo::host::RobotDescription truth = endo::test::perturbedRobot(nominal, 3, true, false);
  const std::vector<cal::TipPrediction> tips = cal::predictTips(
      truth, endo::host::ShapeModel::kConstantCurvature, cal::commandDisplacements(nominal, rec));
  cal::Dataset measured = rec;
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (size_t r = 0; r < tips.size(); ++r) {
    ASSERT_TRUE(tips[r].ok) << tips[r].message;
    measured.rows[r].tip_mm =
        tips[r].point_mm + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  const double kOffset = 1.37;
  std::ofstream(dir + "/take.csv") << motiveExport(measured, kOffset, 0.2, 0.05);

  // 3. Merge by time: the clock offset is estimated.
  ASSERT_EQ(shell(kEndo + " merge " + dir + "/rec.csv " + dir + "/take.csv --out " + dir +
                  "/data.csv --max-offset 3 > " + dir + "/merge.txt 2>&1"),
            0)
      << fileText(dir + "/merge.txt");
  const std::string merge_text = fileText(dir + "/merge.txt");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(merge_text, m, std::regex("time offset ([-0-9.]+) s estimated")))
      << merge_text;
  // The robot holds still 0.25 s around each stamp: any offset that keeps the merge window
  // (0.05 s either side) inside that is as good; the estimate is the plateau's middle.
  EXPECT_NEAR(std::stod(m[1]), kOffset, 0.1) << merge_text;
  EXPECT_NE(merge_text.find("40 rows merged, 0 left out"), std::string::npos) << merge_text;

  // 4. Score, fit (constant curvature: zeros, base, marker), score again on held-out rows.
  const std::string data = dir + "/data.csv";
  ASSERT_EQ(shell(kEndo + " evaluate " + data + " --model cc --quiet --json " + dir +
                  "/before.json > " + dir + "/eval.txt 2>&1"),
            0)
      << fileText(dir + "/eval.txt");
  ASSERT_EQ(shell(kEndo + " calibrate " + data + " --model cc --fit zeros,base,marker --quiet " +
                  "--out " + dir + "/calibrated.toml > " + dir + "/fit.txt 2>&1"),
            0)
      << fileText(dir + "/fit.txt");
  ASSERT_EQ(shell(kEndo + " evaluate " + data + " --robot " + dir +
                  "/calibrated.toml --model cc --quiet --json " + dir + "/after.json > " + dir +
                  "/eval.txt 2>&1"),
            0)
      << fileText(dir + "/eval.txt");
  const double before = heldOutOffsetRmse(dir + "/before.json");
  const double after = heldOutOffsetRmse(dir + "/after.json");
  // The zero offsets move the tip by millimetres; after the fit only the noise (0.2 mm per
  // axis: 0.35 mm in 3D) and what 32 training rows cannot pin down remain.
  EXPECT_GT(before, 1.0);
  EXPECT_LT(after, 0.25 * before) << "before " << before << " mm, after " << after << " mm";
  EXPECT_LT(after, 0.8);
  std::printf("held-out offset-removed RMSE: %.3f mm before, %.3f mm after calibration\n", before,
              after);
}
