#include "common.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "endo/core/angles.h"
#include "endo/host/design.hpp"

namespace endo::tool {

CLI::Option* addRobotOption(CLI::App* cmd, std::string& path) {
  return cmd
      ->add_option("robot-file,--robot", path,
                   "Robot description file (default: robots/endo.toml or $ENDO_ROBOT)")
      ->type_name("FILE");
}

host::RobotDescription loadRobot(const std::string& path) {
  return host::loadRobotDescription(path.empty() ? host::defaultRobotPath() : path);
}

void requireFinite(double value, const std::string& what) {
  if (!std::isfinite(value)) {
    throw std::runtime_error(what + " is not finite (" + std::to_string(value) +
                             "): the model has no answer for this robot and configuration");
  }
}

void requireFinite(const Eigen::Vector3d& value, const std::string& what) {
  for (int i = 0; i < 3; ++i) requireFinite(value[i], what + " " + "xyz"[i]);
}

Mapping parseMapping(const std::string& name) {
  if (name == "paper") return Mapping::kPaper;
  if (name == "cc") return Mapping::kConstantCurvature;
  throw UsageError("unknown mapping \"" + name + "\" (use paper or cc)");
}

host::ShapeModel parseShapeModel(const std::string& name) {
  if (name == "cc") return host::ShapeModel::kConstantCurvature;
  if (name == "pcc") return host::ShapeModel::kPiecewiseConstantCurvature;
  if (name == "cosserat") return host::ShapeModel::kCosserat;
  throw UsageError("unknown model \"" + name + "\" (use cc, pcc or cosserat)");
}

std::string describeModel(const host::ExplorationOptions& options) {
  std::string text = std::string("model ") + host::shapeModelName(options.model) + ", mapping " +
                     mappingName(options.mapping);
  if (options.model == host::ShapeModel::kCosserat) {
    text += options.cosserat.gravity_mps2.norm() > 0 ? ", gravity on" : ", no gravity";
  }
  return text;
}

Pose poseFromAngles(const host::RobotDescription& robot, const std::vector<double>& theta1,
                    const std::vector<double>& theta2, bool radians) {
  const size_t n = static_cast<size_t>(robot.segmentCount());
  if (theta1.size() != n || theta2.size() != n) {
    throw UsageError("the robot has " + std::to_string(n) +
                     " segments: give --theta1 and --theta2 with one value each (got " +
                     std::to_string(theta1.size()) + " and " + std::to_string(theta2.size()) + ")");
  }
  const double scale = radians ? 1.0 : kRadPerDeg;
  Pose pose = straightPose();
  for (size_t i = 0; i < n; ++i) {
    pose.theta1_rad[i] = static_cast<float>(theta1[i] * scale);
    pose.theta2_rad[i] = static_cast<float>(theta2[i] * scale);
  }
  return pose;
}

namespace {

// The calibrated model values ([model], [segment.model], [tracker]) as `endo design` lists
// them: per segment the scales and friction, per tendon the five corrections.
nlohmann::json modelCorrectionsJson(const host::RobotDescription& robot) {
  nlohmann::json j;
  const double* g = robot.gravity_direction;
  j["gravity_direction"] = {g[0], g[1], g[2]};
  const host::TrackerPlacement& t = robot.tracker;
  j["tracker"] = {
      {"base_position_mm", {t.base_position_mm[0], t.base_position_mm[1], t.base_position_mm[2]}},
      {"base_rotation_deg",
       {t.base_rotation_deg[0], t.base_rotation_deg[1], t.base_rotation_deg[2]}},
      {"marker_offset_mm", {t.marker_offset_mm[0], t.marker_offset_mm[1], t.marker_offset_mm[2]}}};
  for (size_t i = 0; i < robot.corrections.size(); ++i) {
    const host::SegmentCorrection& c = robot.corrections[i];
    nlohmann::json seg = {{"index", i + 1},
                          {"bending_stiffness_scale", c.bending_stiffness_scale},
                          {"axial_stiffness_scale", c.axial_stiffness_scale},
                          {"torsion_stiffness_scale", c.torsion_stiffness_scale},
                          {"friction_coefficient", c.friction_coefficient}};
    for (const host::TendonCorrection& k : c.tendons) {
      seg["tendon_zero_offset_mm"].push_back(k.zero_offset_mm);
      seg["tendon_compliance_mm_per_N"].push_back(k.compliance_mm_per_N);
      seg["tendon_pretension_N"].push_back(k.pretension_N);
      seg["tendon_angle_offset_deg"].push_back(k.angle_offset_deg);
      seg["tendon_radial_offset_mm"].push_back(k.radial_offset_mm);
    }
    j["segments"].push_back(seg);
  }
  return j;
}

void printModelCorrections(const host::RobotDescription& robot) {
  const double* g = robot.gravity_direction;
  const host::TrackerPlacement& t = robot.tracker;
  std::printf("\nModel corrections ([model], [segment.model]; defaults = uncalibrated)\n");
  std::printf("  gravity direction (base frame) %.4g %.4g %.4g\n", g[0], g[1], g[2]);
  std::printf(
      "  tracker: base at %.4g %.4g %.4g mm, rotation %.4g %.4g %.4g deg, marker %.4g %.4g "
      "%.4g mm\n",
      t.base_position_mm[0], t.base_position_mm[1], t.base_position_mm[2], t.base_rotation_deg[0],
      t.base_rotation_deg[1], t.base_rotation_deg[2], t.marker_offset_mm[0], t.marker_offset_mm[1],
      t.marker_offset_mm[2]);
  std::printf(
      "  seg  EI x   EA x   GJ x   friction  tendon: zero mm, compliance mm/N, "
      "pretension N, angle deg, radial mm\n");
  for (size_t i = 0; i < robot.corrections.size(); ++i) {
    const host::SegmentCorrection& c = robot.corrections[i];
    std::printf("  %3zu  %5.3g  %5.3g  %5.3g  %8.3g ", i + 1, c.bending_stiffness_scale,
                c.axial_stiffness_scale, c.torsion_stiffness_scale, c.friction_coefficient);
    for (size_t k = 0; k < c.tendons.size(); ++k) {
      const host::TendonCorrection& tc = c.tendons[k];
      std::printf(" [%zu] %g/%g/%g/%g/%g", k + 1, tc.zero_offset_mm, tc.compliance_mm_per_N,
                  tc.pretension_N, tc.angle_offset_deg, tc.radial_offset_mm);
    }
    std::printf("\n");
  }
}

}  // namespace

void printDesign(const host::RobotDescription& robot, bool json) {
  const host::DesignReport report = host::computeDesign(robot);
  if (json) {
    nlohmann::json j;
    j["robot"] = robot.name;
    j["file"] = robot.source_path;
    j["spine_length_mm"] = report.spine_length_mm;
    j["psi_max_deg"] = robot.servo_psi_max_deg;
    for (size_t i = 0; i < report.segments.size(); ++i) {
      const host::SegmentDesign& s = report.segments[i];
      j["segments"].push_back({{"segment", i},
                               {"length_mm", s.length_mm},
                               {"max_bend_deg", s.max_bend_deg},
                               {"max_pull_mm", s.max_pull_mm},
                               {"cumulative_pull_mm", s.cumulative_pull_mm},
                               {"pulley_radius_mm", s.pulley_radius_mm},
                               {"pulley_from_eq1", s.pulley_derived},
                               {"tendon_rest_length_mm", s.tendon_rest_length_mm},
                               {"paper_servo_deg", {s.paper.min_deg, s.paper.max_deg}},
                               {"paper_clamped_poses", s.paper.clamped_poses},
                               {"paper_slack_poses", s.paper.slack_poses},
                               {"cc_servo_deg", {s.cc.min_deg, s.cc.max_deg}},
                               {"cc_clamped_poses", s.cc.clamped_poses},
                               {"cc_slack_poses", s.cc.slack_poses}});
    }
    for (const host::BomItem& item : robot.bom) {
      j["bom"].push_back({{"part", item.part}, {"quantity", item.quantity}, {"cost", item.cost}});
    }
    j["bom_total"] = report.bom_total;
    j["currency"] = robot.currency;
    j["sweep_poses"] = report.sweep_poses;
    j["model"] = modelCorrectionsJson(robot);
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("Robot: %s\nFile:  %s\n\n", robot.name.c_str(), robot.source_path.c_str());
  std::printf("Spine: %d segments, %.1f mm straight\n\n", robot.segmentCount(),
              report.spine_length_mm);
  std::printf("Pulleys, eq. (1): R_i * psi_max = sum_{j<=i} S_j,max with psi_max = %.0f deg\n",
              robot.servo_psi_max_deg);
  std::printf("  seg  length  max bend  S_max    sum S_max  pulley R      tendon in spine\n");
  for (size_t i = 0; i < report.segments.size(); ++i) {
    const host::SegmentDesign& s = report.segments[i];
    std::printf("  %3zu  %5.1f mm  %5.1f deg  %5.2f mm  %6.2f mm  %6.2f mm %-6s  %6.1f mm\n", i,
                s.length_mm, s.max_bend_deg, s.max_pull_mm, s.cumulative_pull_mm,
                s.pulley_radius_mm, s.pulley_derived ? "(eq.1)" : "(file)",
                s.tendon_rest_length_mm);
  }
  std::printf(
      "\nServo angles used (%d sweep poses: all segments at max bend in 72 directions, the\n"
      "1728-motion exploration grid, and straight). clamped = poses where a servo could not\n"
      "make the pull asked of it (a limit); slack = poses where a tendon release stopped at the\n"
      "servo's zero and the tendon went slack instead (the far side of a CC bend)\n",
      report.sweep_poses);
  std::printf("  seg  paper mapping                           constant-curvature mapping\n");
  for (size_t i = 0; i < report.segments.size(); ++i) {
    const host::SegmentDesign& s = report.segments[i];
    std::printf(
        "  %3zu  %6.1f .. %6.1f deg %4d clamped %4d slack   %6.1f .. %6.1f deg %4d clamped %4d "
        "slack\n",
        i, s.paper.min_deg, s.paper.max_deg, s.paper.clamped_poses, s.paper.slack_poses,
        s.cc.min_deg, s.cc.max_deg, s.cc.clamped_poses, s.cc.slack_poses);
  }
  printModelCorrections(robot);
  std::printf("\nBill of materials (paper, Table I)\n");
  for (const host::BomItem& item : robot.bom) {
    std::printf("  %-40s %8s  %8.2f %s\n", item.part.c_str(), item.quantity.c_str(), item.cost,
                robot.currency.c_str());
  }
  std::printf("  %-40s %8s  %8.2f %s\n", "Total", "", report.bom_total, robot.currency.c_str());
}

}  // namespace endo::tool
