// Synthetic calibration data: commands of a robot, tips predicted by a model of a "true"
// (perturbed) copy of it, plus noise, so that a fit has known answers.
#pragma once

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "endo/core/mapping.h"
#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/parameters.hpp"
#include "endo/host/calibration/prediction.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::test {

inline std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

inline host::RobotDescription endoRobot() {
  return host::loadRobotDescription(std::string(ENDO_SOURCE_DIR) + "/robots/endo.toml");
}

/// 2 segments of 3 tendons off the cardinal axes (the firmware's variant robot).
inline host::RobotDescription twoSegmentRobot() {
  return host::loadRobotDescription(std::string(ENDO_SOURCE_DIR) +
                                    "/tests/firmware_config/variant_robot.toml");
}

/// The default ENDO with its tendon holes rotated by 15 deg.
inline host::RobotDescription rotatedHolesRobot() {
  std::string text = readText(std::string(ENDO_SOURCE_DIR) + "/robots/endo.toml");
  const std::string from = "angles_deg = [0, 90, 180, 270]";
  text.replace(text.find(from), from.size(), "angles_deg = [15, 105, 195, 285]");
  return host::parseRobotDescription(text, "rotated_holes.toml");
}

struct SyntheticSpec {
  int rows = 300;
  double noise_mm = 0.2;  ///< per axis, Gaussian
  unsigned seed = 7;
  double max_bend_fraction = 0.7;
  int single_pull_levels = 0;  ///< >0: first rows pull each tendon alone to this many levels
  host::ShapeModel model = host::ShapeModel::kConstantCurvature;
};

/// A displacement dataset of random poses (through the robot's mapping) whose tips are the
/// predictions of `truth` plus noise. `nominal` gives the commands (what the board sends).
inline host::calibration::Dataset syntheticDataset(const host::RobotDescription& nominal,
                                                   const host::RobotDescription& truth,
                                                   const SyntheticSpec& spec) {
  namespace cal = host::calibration;
  std::mt19937 rng(spec.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, spec.noise_mm);
  cal::Dataset data;
  data.source = "synthetic.csv";
  data.kind = cal::CommandKind::kDisplacement;
  data.segment_count = nominal.segmentCount();
  for (int s = 0; s < nominal.segmentCount(); ++s)
    data.tendon_counts.push_back(nominal.core.segments[s].tendon_count);
  data.has_time = true;
  std::vector<host::mechanics::TendonValues> pulls;
  std::vector<std::string> labels;
  for (int s = 0; s < nominal.segmentCount() && spec.single_pull_levels > 0; ++s) {
    for (int k = 0; k < nominal.core.segments[s].tendon_count; ++k) {
      for (int level = 1; level <= spec.single_pull_levels; ++level) {
        host::mechanics::TendonValues v;
        v(s, k) = 8.0 * level / spec.single_pull_levels;
        pulls.push_back(v);
        labels.push_back("single");
      }
    }
  }
  const Mapping mapping =
      nominal.default_mapping == "cc" ? Mapping::kConstantCurvature : Mapping::kPaper;
  while (static_cast<int>(pulls.size()) < spec.rows) {
    Pose pose = straightPose();
    for (int s = 0; s < nominal.segmentCount(); ++s) {
      pose.theta1_rad[s] = static_cast<float>(2 * M_PI * unit(rng));
      pose.theta2_rad[s] = static_cast<float>(spec.max_bend_fraction *
                                              nominal.core.segments[s].max_bend_rad * unit(rng));
    }
    TendonPulls p{};
    tendonPulls(mapping, nominal.core, pose, p);
    host::mechanics::TendonValues v;
    for (int s = 0; s < nominal.segmentCount(); ++s)
      for (int k = 0; k < nominal.core.segments[s].tendon_count; ++k)
        v(s, k) = std::max(0.0f, p.pull_mm[s][k]);
    pulls.push_back(v);
    labels.push_back("random");
  }
  const std::vector<cal::TipPrediction> tips = cal::predictTips(truth, spec.model, pulls);
  for (size_t r = 0; r < pulls.size(); ++r) {
    cal::Sample row;
    row.time_s = 0.5 * static_cast<double>(r);
    for (int s = 0; s < nominal.segmentCount(); ++s)
      for (int k = 0; k < nominal.core.segments[s].tendon_count; ++k)
        row.command.push_back(pulls[r](s, k));
    row.tip_mm = tips[r].point_mm + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    row.label = labels[r];
    row.line = static_cast<int>(r) + 2;
    if (!tips[r].ok) continue;
    data.rows.push_back(row);
  }
  cal::assignBlockSplit(data);
  return data;
}

/// A copy of robot with a known placement and known tendon corrections.
inline host::RobotDescription perturbedRobot(const host::RobotDescription& robot, unsigned seed,
                                             bool zeros, bool angles) {
  host::RobotDescription t = robot;
  host::calibration::ensureCorrections(t);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& seg : t.corrections) {
    for (auto& c : seg.tendons) {
      if (zeros) c.zero_offset_mm = 1.5 * u(rng);
      if (angles) c.angle_offset_deg = 6 * u(rng);
    }
  }
  const double pos[3] = {120, -40, 35}, rot[3] = {8, -12, 35}, marker[3] = {1.5, -2, 6};
  for (int i = 0; i < 3; ++i) {
    t.tracker.base_position_mm[i] = pos[i];
    t.tracker.base_rotation_deg[i] = rot[i];
    t.tracker.marker_offset_mm[i] = marker[i];
  }
  return t;
}

}  // namespace endo::test
