// Merging a Motive export into a recording: the clock offset found, positions taken at rest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "endo/host/calibration/merge.hpp"
#include "synthetic.hpp"

namespace endo::host::calibration {
namespace {

// Timing of a recording: row i's move starts at start[i], lasts move[i], then the robot holds
// until start[i + 1]; the row is stamped mid-hold. Irregular, as real moves are.
struct Timing {
  std::vector<double> start, move;
};

Timing irregularTiming(size_t rows) {
  Timing t;
  double now = 0.5;
  for (size_t i = 0; i < rows; ++i) {
    const double move = 0.3 + 0.5 * std::fmod(0.37 * static_cast<double>(i * i + 3), 1.0);
    const double hold = 0.3 + 0.3 * std::fmod(0.61 * static_cast<double>(i + 1), 1.0);
    t.start.push_back(now);
    t.move.push_back(move);
    now += move + hold;
  }
  t.start.push_back(now);
  return t;
}

// A Motive export at 100 Hz of a tip following those moves; the tracker's clock runs `offset`
// ahead of the recording's.
std::string motiveExport(const Dataset& rec, const Timing& timing, double offset) {
  std::string text =
      "Format Version,1.23,Take Name,merge,Capture Frame Rate,100.000000,Rotation "
      "Type,Quaternion,Length "
      "Units,Millimeters,Coordinate Space,Global\n\n"
      ",,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body\n"
      ",,tip,tip,tip,tip,tip,tip,tip\n,,1,1,1,1,1,1,1\n"
      ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position\n"
      "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z\n";
  const int frames = static_cast<int>((timing.start.back() + offset + 2) * 100);
  for (int f = 0; f < frames; ++f) {
    const double t = f / 100.0;
    const double local = t - offset;  // recording clock
    Eigen::Vector3d p(0, 0, 150);
    for (size_t i = 0; i < rec.rows.size(); ++i) {
      if (local < timing.start[i]) break;
      const Eigen::Vector3d from = i == 0 ? Eigen::Vector3d(0, 0, 150) : rec.rows[i - 1].tip_mm;
      const double a = std::min(1.0, (local - timing.start[i]) / timing.move[i]);
      p = from + a * (rec.rows[i].tip_mm - from);
    }
    char line[160];
    if (f == 250) {
      std::snprintf(line, sizeof line, "%d,%.6f,,,,,,,\n", f, t);  // occluded
    } else {
      std::snprintf(line, sizeof line, "%d,%.6f,0,0,0,1,%.5f,%.5f,%.5f\n", f, t, p.x(), p.y(),
                    p.z());
    }
    text += line;
  }
  return text;
}

TEST(Merge, FindsTheClockOffsetAndTakesTheTipAtRest) {
  const RobotDescription robot = test::endoRobot();
  test::SyntheticSpec spec;
  spec.rows = 30;
  spec.noise_mm = 0;
  Dataset truth = test::syntheticDataset(robot, robot, spec);
  const Timing timing = irregularTiming(truth.rows.size());
  for (size_t i = 0; i < truth.rows.size(); ++i) {
    truth.rows[i].time_s = 0.5 * (timing.start[i] + timing.move[i] + timing.start[i + 1]);
  }
  Dataset rec = truth;
  rec.has_tip = false;
  const TrackerTrack track = parseMotiveTrack(motiveExport(truth, timing, 2.37), "take.csv");
  MergeOptions options;
  MergeReport report;
  const Dataset merged = mergeTrack(rec, track, options, &report);
  EXPECT_NEAR(report.offset_s, 2.37, 0.03);
  EXPECT_LT(report.speed_at_rows_mm_per_s, 0.05 * report.median_speed_mm_per_s);
  ASSERT_EQ(merged.rows.size(), truth.rows.size());
  for (size_t i = 0; i < truth.rows.size(); ++i) {
    EXPECT_LT((merged.rows[i].tip_mm - truth.rows[i].tip_mm).norm(), 1e-3) << i;
  }
  // A given offset is used as is; by index, row i takes frame sync + i.
  options.estimate_offset = false;
  options.offset_s = 2.37;
  EXPECT_EQ(mergeTrack(rec, track, options, &report).rows.size(), truth.rows.size());
  options.sync_frame = 240;
  const Dataset by_index = mergeTrack(rec, track, options, &report);
  EXPECT_EQ(report.rows_without_tracking, 1);  // frame 250 is occluded: reported, left out
  EXPECT_EQ(by_index.rows.size(), truth.rows.size() - 1);
  // Without time stamps there is nothing to merge by time.
  rec.has_time = false;
  options.sync_frame = -1;
  EXPECT_THROW(mergeTrack(rec, track, options, &report), DatasetError);
}

}  // namespace
}  // namespace endo::host::calibration
