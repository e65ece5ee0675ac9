// endo fk: forward kinematics of one configuration: disc frames and tip, text or JSON.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/pcc.hpp"
#include <fstream>
#include <stdexcept>

namespace endo::tool {

namespace {
namespace mechanics = host::mechanics;

nlohmann::json frameJson(const host::Frame& f) {
  const Eigen::Vector3d p = f.translation();
  const Eigen::Matrix3d r = f.linear();
  return {{"position_mm", {p.x(), p.y(), p.z()}},
          {"rotation", {{r(0, 0), r(0, 1), r(0, 2)}, {r(1, 0), r(1, 1), r(1, 2)}, {r(2, 0), r(2, 1), r(2, 2)}}}};
}

struct FkArgs {
  std::string robot_path;
  std::vector<double> theta1, theta2;
  bool radians = false;
  bool json = false;
  std::string mapping;
  std::string model = "cc";
  bool no_gravity = false;
  std::vector<double> gravity;     // m/s^2, world frame
  std::vector<double> tensions;    // N, segment by segment, tendon by tendon
  std::vector<double> tip_force;   // N
  std::vector<double> tip_moment;  // N mm
  std::string csv_path;
};

// Result of the model: frames, and for Cosserat the solver's report.
struct ModelOutput {
  host::SpineFrames frames;
  bool cosserat = false;
  mechanics::CosseratResult result;
};

Eigen::Vector3d vector3(const std::vector<double>& v, const char* what) {
  if (v.size() != 3) throw UsageError(std::string(what) + " takes 3 values (x y z)");
  return {v[0], v[1], v[2]};
}

void writeFramesCsv(const host::SpineFrames& frames, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << "segment,disc,x_mm,y_mm,z_mm,r00,r01,r02,r10,r11,r12,r20,r21,r22\n";
  for (size_t d = 0; d < frames.discs.size(); ++d) {
    const Eigen::Vector3d p = frames.discs[d].translation();
    const Eigen::Matrix3d r = frames.discs[d].linear();
    out << frames.segment_of_disc[d] + 1 << "," << d + 1 << "," << p.x() << "," << p.y() << "," << p.z();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out << "," << r(i, j);
    out << "\n";
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

void runFk(const FkArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  const bool by_tension = !args.tensions.empty();
  if (by_tension && args.model != "cosserat") {
    throw UsageError("--tensions drives the Cosserat model: add --model cosserat");
  }
  if (!by_tension && (args.theta1.empty() || args.theta2.empty())) {
    throw UsageError("give the configuration (--theta1 and --theta2) or, with --model cosserat, --tensions");
  }
  const Pose pose = by_tension ? straightPose() : poseFromAngles(robot, args.theta1, args.theta2, args.radians);
  const Mapping mapping = parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  TendonPulls pulls{};
  tendonPulls(mapping, robot.core, pose, pulls);
  ServoTargets servos{};
  pullsToServoTargets(robot.core, pulls, servos);

  ModelOutput model;
  if (args.model == "cc") {
    model.frames = host::forwardKinematics(robot.core, pose);
  } else if (args.model == "pcc") {
    model.frames = mechanics::pccForwardKinematics(robot.core, pose);
  } else {
    model.cosserat = true;
    mechanics::CosseratOptions options;
    if (args.no_gravity) options.gravity_mps2.setZero();
    if (!args.gravity.empty()) options.gravity_mps2 = vector3(args.gravity, "--gravity");
    if (!args.tip_force.empty()) options.tip_force_N = vector3(args.tip_force, "--tip-force");
    if (!args.tip_moment.empty()) options.tip_moment_Nmm = vector3(args.tip_moment, "--tip-moment");
    if (by_tension) {
      int total = 0;
      for (int i = 0; i < robot.segmentCount(); ++i) total += robot.core.segments[i].tendon_count;
      if (static_cast<int>(args.tensions.size()) != total) {
        throw UsageError("--tensions needs one value per tendon (" + std::to_string(total) +
                                    "), segment by segment, base first");
      }
      mechanics::TendonValues tensions;
      int n = 0;
      for (int i = 0; i < robot.segmentCount(); ++i)
        for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) tensions(i, k) = args.tensions[n++];
      model.result = mechanics::solveTensions(robot, tensions, options);
    } else {
      // Drive the rod with what the servos really set: the pulls of the clamped angles.
      TendonPulls achieved{};
      for (int i = 0; i < robot.segmentCount(); ++i)
        for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
          achieved.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo, servos.servo[i][k].angle_deg);
      model.result = mechanics::solveDisplacements(robot, achieved, options);
    }
    if (!model.result.ok()) {
      throw std::runtime_error(std::string("Cosserat solve failed (") + mechanics::solveStatusName(model.result.status) +
                               "): " + model.result.message);
    }
    model.frames = model.result.frames;
  }
  const host::SpineFrames& frames = model.frames;
  if (!args.csv_path.empty()) writeFramesCsv(frames, args.csv_path);

  if (args.json) {
    nlohmann::json j;
    j["robot"] = robot.name;
    j["model"] = args.model;
    if (model.cosserat) {
      const mechanics::CosseratResult& r = model.result;
      nlohmann::json solve = {{"iterations", r.iterations}, {"residual", r.residual}, {"message", r.message}};
      for (int i = 0; i < robot.segmentCount(); ++i)
        for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
          solve["tendons"].push_back({{"segment", i + 1}, {"tendon", k}, {"tension_N", r.tensions_N(i, k)},
                                      {"length_change_mm", r.length_change_mm(i, k)}, {"slack_mm", r.slack_mm(i, k)}});
        }
      j["cosserat"] = solve;
    }
    j["mapping"] = mappingName(mapping);
    for (int i = 0; i < robot.segmentCount(); ++i) {
      nlohmann::json seg = {{"theta1_rad", pose.theta1_rad[i]}, {"theta2_rad", pose.theta2_rad[i]}};
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
        const ServoTarget& t = servos.servo[i][k];
        seg["tendons"].push_back({{"channel", robot.core.segments[i].tendons[k].servo.channel},
                                  {"pull_mm", pulls.pull_mm[i][k]},
                                  {"servo_deg", t.angle_deg},
                                  {"ticks", t.ticks},
                                  {"limit", t.limit == kWithinLimits ? "ok" : t.limit == kClampedLow ? "clamped_low" : "clamped_high"}});
      }
      j["segments"].push_back(seg);
    }
    for (size_t d = 0; d < frames.discs.size(); ++d) {
      nlohmann::json disc = frameJson(frames.discs[d]);
      disc["segment"] = frames.segment_of_disc[d] + 1;
      j["discs"].push_back(disc);
    }
    j["tip"] = frameJson(frames.tip);
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("Robot: %s, mapping %s, model %s\n", robot.name.c_str(), mappingName(mapping), args.model.c_str());
  for (int i = 0; i < robot.segmentCount(); ++i) {
    std::printf("segment %d: theta1 %7.2f deg  theta2 %7.2f deg\n", i + 1, pose.theta1_rad[i] * 57.29577951,
                pose.theta2_rad[i] * 57.29577951);
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const ServoTarget& t = servos.servo[i][k];
      std::printf("  tendon %d (ch %2d): pull %7.3f mm  servo %6.2f deg  %4u ticks%s\n", k,
                  robot.core.segments[i].tendons[k].servo.channel, pulls.pull_mm[i][k], t.angle_deg, t.ticks,
                  t.limit == kClampedHigh ? "  CLAMPED (max)" : t.limit == kClampedLow ? "  CLAMPED (min)" : "");
    }
  }
  if (model.cosserat) {
    const mechanics::CosseratResult& r = model.result;
    std::printf("\nCosserat solve: %s\n", r.message.c_str());
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
        std::printf("  segment %d tendon %d: tension %8.3f N  shortened %8.3f mm  slack %7.3f mm\n", i + 1, k,
                    r.tensions_N(i, k), r.length_change_mm(i, k), r.slack_mm(i, k));
  }
  std::printf("\n seg disc      x mm      y mm      z mm    axis x   axis y   axis z\n");
  for (size_t d = 0; d < frames.discs.size(); ++d) {
    const Eigen::Vector3d p = frames.discs[d].translation();
    const Eigen::Vector3d z = frames.discs[d].linear().col(2);
    std::printf(" %3d %4zu %9.3f %9.3f %9.3f  %7.4f  %7.4f  %7.4f\n", frames.segment_of_disc[d] + 1, d + 1, p.x(),
                p.y(), p.z(), z.x(), z.y(), z.z());
  }
  const Eigen::Vector3d p = frames.tip.translation();
  std::printf("tip      %9.3f %9.3f %9.3f   (|tip| %.3f mm)\n", p.x(), p.y(), p.z(), p.norm());
}

}  // namespace

void addFkCommand(CLI::App& app) {
  auto args = std::make_shared<FkArgs>();
  auto* cmd = app.add_subcommand("fk", "Forward kinematics of one configuration: disc frames, tip, tendon pulls and servo commands");
  addRobotOption(cmd, args->robot_path);
  cmd->add_option("--theta1", args->theta1, "Bending direction of each segment, base first (deg)")->expected(1, 6);
  cmd->add_option("--theta2", args->theta2, "Bending angle of each segment, base first (deg)")->expected(1, 6);
  cmd->add_flag("--rad", args->radians, "Angles are in radians");
  cmd->add_option("--mapping", args->mapping, "Tendon mapping for the servo commands: paper or cc (default: the robot file's)")
      ->check(CLI::IsMember({"paper", "cc"}));
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_option("--model", args->model,
                  "Shape model: cc (one arc per segment), pcc (an arc per disc gap) or cosserat (rod statics: by default "
                  "driven by the tendon displacements the mapping's clamped servo angles make)")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_option("--tensions", args->tensions, "Cosserat: drive by tendon tensions instead (N, every tendon, segment by segment)")
      ->expected(1, 48);
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat: no gravity");
  cmd->add_option("--gravity", args->gravity, "Cosserat: gravity vector in m/s^2 (default 0 0 -9.81)")->expected(3);
  cmd->add_option("--tip-force", args->tip_force, "Cosserat: point force at the tip, N (x y z)")->expected(3);
  cmd->add_option("--tip-moment", args->tip_moment, "Cosserat: point moment at the tip, N mm (x y z)")->expected(3);
  cmd->add_option("--csv", args->csv_path, "Also write the disc frames as CSV (for plotting)");
  cmd->callback([args] { runFk(*args); });
}

}  // namespace endo::tool
