// endo fk: forward kinematics of one configuration: disc frames and tip, text or JSON.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cc_inverse.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/pcc.hpp"

namespace endo::tool {

namespace {
namespace mechanics = host::mechanics;

nlohmann::json frameJson(const host::Frame& f) {
  const Eigen::Vector3d p = f.translation();
  const Eigen::Matrix3d r = f.linear();
  return {
      {"position_mm", {p.x(), p.y(), p.z()}},
      {"rotation",
       {{r(0, 0), r(0, 1), r(0, 2)}, {r(1, 0), r(1, 1), r(1, 2)}, {r(2, 0), r(2, 1), r(2, 2)}}}};
}

struct FkArgs {
  std::string robot_path;
  std::vector<double> theta1, theta2;
  bool radians = false;
  bool json = false;
  std::string mapping;
  std::string model = "cc";
  bool no_gravity = false;
  std::vector<double> gravity;        // m/s^2, world frame
  std::vector<double> tensions;       // N, segment by segment, tendon by tendon
  std::vector<double> displacements;  // mm, segment by segment, tendon by tendon
  std::vector<double> tip_force;      // N
  std::vector<double> tip_moment;     // N mm
  std::string csv_path;
  bool clamp = false;  ///< clamp a bend outside 0..max_bend_deg instead of refusing it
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
    out << frames.segment_of_disc[d] << "," << d << "," << p.x() << "," << p.y() << "," << p.z();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out << "," << r(i, j);
    out << "\n";
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

// One value per tendon, segment by segment, base first (--tensions, --displacements).
mechanics::TendonValues perTendon(const host::RobotDescription& robot,
                                  const std::vector<double>& values, const char* option,
                                  const char* unit) {
  int total = 0;
  for (int i = 0; i < robot.segmentCount(); ++i) total += robot.core.segments[i].tendon_count;
  if (static_cast<int>(values.size()) != total) {
    throw UsageError(std::string(option) + " needs one value per tendon (" + std::to_string(total) +
                     ", " + unit + "), segment by segment, base first; got " +
                     std::to_string(values.size()));
  }
  mechanics::TendonValues out;
  int n = 0;
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      if (!std::isfinite(values[n]))
        throw UsageError(std::string(option) + ": values must be finite");
      out(i, k) = values[n++];
    }
  return out;
}

// A bend the firmware refuses (`out of range`): below 0 or beyond the segment's max_bend_deg,
// with the firmware's tolerance of one binary-angle unit. Refused like the firmware, naming
// the field, or clamped to the limit when the user asks for it (--clamp).
void checkBends(const host::RobotDescription& robot, bool clamp, Pose& pose) {
  const float tolerance_rad = static_cast<float>(2.0 * kPi / 65536.0);
  for (int i = 0; i < robot.segmentCount(); ++i) {
    const float max_rad = robot.core.segments[i].max_bend_rad;
    float& bend = pose.theta2_rad[i];
    if (bend >= 0.0f && bend <= max_rad + tolerance_rad) continue;
    const float limit = bend < 0.0f ? 0.0f : max_rad;
    char what[160];
    std::snprintf(what, sizeof what,
                  "--theta2: segment %d: %.2f deg is outside 0..%.2f deg (its max_bend_deg)", i,
                  bend * kDegPerRad, max_rad * kDegPerRad);
    if (!clamp) throw UsageError(std::string(what) + "; --clamp clamps it");
    std::fprintf(stderr, "endo: fk: %s: clamped to %.2f deg\n", what, limit * kDegPerRad);
    bend = limit;
  }
}

// The Cosserat solve: by tensions (--tensions) or by the displacements the servos really set.
mechanics::CosseratResult solveCosserat(const host::RobotDescription& robot, const FkArgs& args,
                                        const ServoTargets& servos) {
  mechanics::CosseratOptions options;
  if (args.no_gravity) options.gravity_mps2.setZero();
  if (!args.gravity.empty()) options.gravity_mps2 = vector3(args.gravity, "--gravity");
  if (!args.tip_force.empty()) options.tip_force_N = vector3(args.tip_force, "--tip-force");
  if (!args.tip_moment.empty()) options.tip_moment_Nmm = vector3(args.tip_moment, "--tip-moment");
  mechanics::CosseratResult result;
  if (!args.tensions.empty()) {
    result = mechanics::solveTensions(robot, perTendon(robot, args.tensions, "--tensions", "N"),
                                      options);
  } else if (!args.displacements.empty()) {
    // The displacements as given (a servo's clamp is the caller's business here).
    result = mechanics::solveDisplacements(
        robot, perTendon(robot, args.displacements, "--displacements", "mm"), options);
  } else {
    // Drive the rod with what the servos really set: the pulls of the clamped angles.
    TendonPulls achieved{};
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
        achieved.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo,
                                                     servos.servo[i][k].angle_deg);
    result = mechanics::solveDisplacements(robot, achieved, options);
  }
  if (!result.ok()) {
    throw std::runtime_error(std::string("Cosserat solve failed (") +
                             mechanics::solveStatusName(result.status) + "): " + result.message);
  }
  return result;
}

// Everything fk prints, computed: the pose, the mapping's commands and the model's shape.
struct FkResult {
  Pose pose{};
  Mapping mapping = Mapping::kPaper;
  TendonPulls pulls{};
  ServoTargets servos{};
  ModelOutput model;
};

FkResult computeFk(const host::RobotDescription& robot, const FkArgs& args) {
  const bool by_tension = !args.tensions.empty();
  const bool by_displacement = !args.displacements.empty();
  if (by_tension && args.model != "cosserat") {
    throw UsageError("--tensions drives the Cosserat model: add --model cosserat");
  }
  if (by_tension && by_displacement) {
    throw UsageError("give --tensions or --displacements, not both");
  }
  if ((by_tension || by_displacement) && (!args.theta1.empty() || !args.theta2.empty())) {
    throw UsageError(
        "--theta1/--theta2 and --tensions/--displacements are different commands: give one");
  }
  if (!by_tension && !by_displacement && (args.theta1.empty() || args.theta2.empty())) {
    throw UsageError(
        "give the configuration (--theta1 and --theta2), the tendon displacements "
        "(--displacements) or, with --model cosserat, --tensions");
  }
  FkResult r;
  r.pose = straightPose();
  r.mapping = parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  if (by_displacement) {
    const mechanics::TendonValues displacements =
        perTendon(robot, args.displacements, "--displacements", "mm");
    // CC and PCC: the configuration the pulls mean (the inverse of the CC mapping, with slack).
    if (args.model != "cosserat") {
      r.pose = mechanics::ccPoseFromDisplacements(robot, displacements).pose;
    }
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
        r.pulls.pull_mm[i][k] = static_cast<float>(displacements(i, k));
  } else {
    if (!by_tension) r.pose = poseFromAngles(robot, args.theta1, args.theta2, args.radians);
    checkBends(robot, args.clamp, r.pose);
    if (tendonPulls(r.mapping, robot.core, r.pose, r.pulls) != MappingStatus::kOk) {
      throw std::runtime_error(std::string("the ") + mappingName(r.mapping) +
                               " mapping cannot drive this robot");
    }
  }
  pullsToServoTargets(robot.core, r.pulls, r.servos);
  if (args.model == "cc") {
    r.model.frames = host::forwardKinematics(robot.core, r.pose);
  } else if (args.model == "pcc") {
    r.model.frames = mechanics::pccForwardKinematics(robot.core, r.pose);
  } else {
    r.model.cosserat = true;
    r.model.result = solveCosserat(robot, args, r.servos);
    r.model.frames = r.model.result.frames;
  }
  return r;
}

void requireFiniteFrame(const host::Frame& frame, const std::string& what) {
  requireFinite(Eigen::Vector3d(frame.translation()), what + " position");
  for (int c = 0; c < 3; ++c)
    requireFinite(Eigen::Vector3d(frame.linear().col(c)), what + " rotation");
}

// No NaN or infinity is printed as an answer: a non-finite value anywhere is an error.
void requireFiniteResult(const host::RobotDescription& robot, const FkResult& r) {
  for (int i = 0; i < robot.segmentCount(); ++i) {
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const std::string tendon = "segment " + std::to_string(i) + " tendon " + std::to_string(k);
      requireFinite(r.pulls.pull_mm[i][k], tendon + " pull");
      requireFinite(r.servos.servo[i][k].angle_deg, tendon + " servo angle");
      if (r.model.cosserat) {
        requireFinite(r.model.result.tensions_N(i, k), tendon + " tension");
        requireFinite(r.model.result.length_change_mm(i, k), tendon + " shortening");
        requireFinite(r.model.result.slack_mm(i, k), tendon + " slack");
      }
    }
  }
  for (size_t d = 0; d < r.model.frames.discs.size(); ++d) {
    requireFiniteFrame(r.model.frames.discs[d], "disc " + std::to_string(d));
  }
  requireFiniteFrame(r.model.frames.tip, "tip");
}

const char* limitName(const ServoTarget& t) {
  return t.limit == kWithinLimits ? "ok" : t.limit == kClampedLow ? "clamped_low" : "clamped_high";
}

// JSON: angles in degrees like the input, every unit named in its key, indices from 0 as in
// the serial protocol.
void printFkJson(const host::RobotDescription& robot, const FkArgs& args, const FkResult& r) {
  nlohmann::json j;
  j["robot"] = robot.name;
  j["model"] = args.model;
  if (r.model.cosserat) {
    const mechanics::CosseratResult& c = r.model.result;
    nlohmann::json solve = {
        {"iterations", c.iterations}, {"residual", c.residual}, {"message", c.message}};
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
        solve["tendons"].push_back({{"segment", i},
                                    {"tendon", k},
                                    {"tension_N", c.tensions_N(i, k)},
                                    {"length_change_mm", c.length_change_mm(i, k)},
                                    {"slack_mm", c.slack_mm(i, k)}});
      }
    j["cosserat"] = solve;
  }
  j["mapping"] = mappingName(r.mapping);
  for (int i = 0; i < robot.segmentCount(); ++i) {
    nlohmann::json seg = {{"segment", i},
                          {"theta1_deg", r.pose.theta1_rad[i] * kDegPerRad},
                          {"theta2_deg", r.pose.theta2_rad[i] * kDegPerRad}};
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const ServoTarget& t = r.servos.servo[i][k];
      seg["tendons"].push_back({{"tendon", k},
                                {"channel", robot.core.segments[i].tendons[k].servo.channel},
                                {"pull_mm", r.pulls.pull_mm[i][k]},
                                {"servo_deg", t.angle_deg},
                                {"ticks", t.ticks},
                                {"limit", limitName(t)}});
    }
    j["segments"].push_back(seg);
  }
  for (size_t d = 0; d < r.model.frames.discs.size(); ++d) {
    nlohmann::json disc = frameJson(r.model.frames.discs[d]);
    disc["disc"] = d;
    disc["segment"] = r.model.frames.segment_of_disc[d];
    j["discs"].push_back(disc);
  }
  j["tip"] = frameJson(r.model.frames.tip);
  std::printf("%s\n", j.dump(2).c_str());
}

void printFkText(const host::RobotDescription& robot, const FkArgs& args, const FkResult& r) {
  std::printf("Robot: %s, mapping %s, model %s\n", robot.name.c_str(), mappingName(r.mapping),
              args.model.c_str());
  for (int i = 0; i < robot.segmentCount(); ++i) {
    std::printf("segment %d: theta1 %7.2f deg  theta2 %7.2f deg\n", i,
                r.pose.theta1_rad[i] * kDegPerRad, r.pose.theta2_rad[i] * kDegPerRad);
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const ServoTarget& t = r.servos.servo[i][k];
      std::printf("  tendon %d (ch %2d): pull %7.3f mm  servo %6.2f deg  %4u ticks%s\n", k,
                  robot.core.segments[i].tendons[k].servo.channel, r.pulls.pull_mm[i][k],
                  t.angle_deg, t.ticks,
                  t.limit == kClampedHigh  ? "  CLAMPED (max)"
                  : t.limit == kClampedLow ? "  CLAMPED (min)"
                                           : "");
    }
  }
  if (r.model.cosserat) {
    const mechanics::CosseratResult& c = r.model.result;
    std::printf("\nCosserat solve: %s\n", c.message.c_str());
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
        std::printf("  segment %d tendon %d: tension %8.3f N  shortened %8.3f mm  slack %7.3f mm\n",
                    i, k, c.tensions_N(i, k), c.length_change_mm(i, k), c.slack_mm(i, k));
  }
  const host::SpineFrames& frames = r.model.frames;
  std::printf("\n seg disc      x mm      y mm      z mm    axis x   axis y   axis z\n");
  for (size_t d = 0; d < frames.discs.size(); ++d) {
    const Eigen::Vector3d p = frames.discs[d].translation();
    const Eigen::Vector3d z = frames.discs[d].linear().col(2);
    std::printf(" %3d %4zu %9.3f %9.3f %9.3f  %7.4f  %7.4f  %7.4f\n", frames.segment_of_disc[d], d,
                p.x(), p.y(), p.z(), z.x(), z.y(), z.z());
  }
  const Eigen::Vector3d p = frames.tip.translation();
  std::printf("tip      %9.3f %9.3f %9.3f   (|tip| %.3f mm)\n", p.x(), p.y(), p.z(), p.norm());
}

void runFk(const FkArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  const FkResult r = computeFk(robot, args);
  requireFiniteResult(robot, r);
  if (!args.csv_path.empty()) writeFramesCsv(r.model.frames, args.csv_path);
  if (args.json) {
    printFkJson(robot, args, r);
  } else {
    printFkText(robot, args, r);
  }
}

}  // namespace

void addFkCommand(CLI::App& app) {
  auto args = std::make_shared<FkArgs>();
  auto* cmd = app.add_subcommand(
      "fk",
      "Forward kinematics of one configuration: disc frames, tip, tendon pulls and servo commands");
  addRobotOption(cmd, args->robot_path);
  cmd->add_option("--theta1", args->theta1, "Bending direction of each segment, base first (deg)")
      ->expected(1, 6);
  cmd->add_option("--theta2", args->theta2, "Bending angle of each segment, base first (deg)")
      ->expected(1, 6);
  cmd->add_flag("--rad", args->radians, "Angles are in radians");
  cmd->add_flag(
      "--clamp", args->clamp,
      "Clamp a bend outside 0..max_bend_deg to the limit (default: refuse it, like the firmware)");
  cmd->add_option("--mapping", args->mapping,
                  "Tendon mapping for the servo commands: paper or cc (default: the robot file's)")
      ->check(CLI::IsMember({"paper", "cc"}));
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_option("--model", args->model,
                  "Shape model: cc (one arc per segment), pcc (an arc per disc gap) or cosserat "
                  "(rod statics: by default "
                  "driven by the tendon displacements the mapping's clamped servo angles make)")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_option(
         "--tensions", args->tensions,
         "Cosserat: drive by tendon tensions instead (N, every tendon, segment by segment)")
      ->expected(1, 48);
  cmd->add_option("--displacements", args->displacements,
                  "Drive by tendon displacements instead (mm, positive = pulled in, every tendon, "
                  "segment by segment, base first); cc and pcc recover the configuration by "
                  "inverting the CC mapping")
      ->expected(1, 48);
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat: no gravity");
  cmd->add_option("--gravity", args->gravity,
                  "Cosserat: gravity vector in m/s^2 (default 0 0 -9.81)")
      ->expected(3);
  cmd->add_option("--tip-force", args->tip_force, "Cosserat: point force at the tip, N (x y z)")
      ->expected(3);
  cmd->add_option("--tip-moment", args->tip_moment,
                  "Cosserat: point moment at the tip, N mm (x y z)")
      ->expected(3);
  cmd->add_option("--csv", args->csv_path, "Also write the disc frames as CSV (for plotting)");
  cmd->callback([args] { runFk(*args); });
}

}  // namespace endo::tool
