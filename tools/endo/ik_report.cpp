#include "ik_report.hpp"

#include <cmath>
#include <cstdio>

#include "common.hpp"
#include "exit_codes.hpp"

namespace endo::tool {

namespace {
constexpr double kDeg = 57.29577951308232;

Eigen::Vector3d vector3(const std::vector<double>& v, const char* what) {
  if (v.size() != 3) throw UsageError(std::string(what) + " takes 3 values (x y z)");
  return {v[0], v[1], v[2]};
}

const char* limitName(uint8_t limit) {
  return limit == kWithinLimits ? "ok" : limit == kClampedLow ? "clamped_low" : "clamped_high";
}
}  // namespace

void addIkOptions(CLI::App* cmd, IkArgs& args) {
  addRobotOption(cmd, args.robot_path);
  cmd->add_option("--model", args.model, "Model that predicts the tip: cc, pcc or cosserat")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_option("--mapping", args.mapping,
                  "Tendon mapping of the command: paper or cc (default: the robot file's)")
      ->check(CLI::IsMember({"paper", "cc"}));
  cmd->add_option("--goal", args.goal,
                  "Use of the redundancy: closest (to --from, else straight), least-bending, "
                  "mid-range (servos "
                  "away from their limits)")
      ->check(CLI::IsMember({"closest", "least-bending", "mid-range"}))
      ->capture_default_str();
  cmd->add_option(
         "--command", args.command,
         "Cosserat: solve for the pose (theta1/theta2 through the mapping) or for the tendon "
         "displacements directly")
      ->check(CLI::IsMember({"pose", "tendons"}))
      ->capture_default_str();
  cmd->add_option("--from", args.from,
                  "Start and reference pose: theta1 theta2 per segment in deg, base first (as the "
                  "firmware's pose)")
      ->expected(2, 12);
  cmd->add_option("--tolerance", args.tolerance_mm,
                  "Largest tip error of the command as the board makes it, mm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-gravity", args.no_gravity, "Cosserat: no gravity");
  cmd->add_option("--gravity", args.gravity,
                  "Cosserat: gravity vector in m/s^2 (default 0 0 -9.81)")
      ->expected(3);
  cmd->add_option("--tip-force", args.tip_force, "Cosserat: point force at the tip, N (x y z)")
      ->expected(3);
}

bool fromPose(const host::RobotDescription& robot, const IkArgs& args, Pose& pose) {
  if (args.from.empty()) return false;
  const size_t n = static_cast<size_t>(robot.segmentCount());
  if (args.from.size() != 2 * n) {
    throw UsageError("--from takes theta1 theta2 for each of the robot's " + std::to_string(n) +
                     " segments (" + std::to_string(2 * n) + " values, deg), got " +
                     std::to_string(args.from.size()));
  }
  std::vector<double> t1, t2;
  for (size_t i = 0; i < n; ++i) {
    t1.push_back(args.from[2 * i]);
    t2.push_back(args.from[2 * i + 1]);
  }
  pose = poseFromAngles(robot, t1, t2, false);
  return true;
}

host::ik::IkSolver makeSolverFromArgs(const host::RobotDescription& robot, const IkArgs& args) {
  namespace ik = host::ik;
  ik::IkOptions options;
  options.goal = ik::parseGoal(args.goal);
  options.command_tolerance_mm = args.tolerance_mm;
  options.constraints.mapping =
      parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  const host::ShapeModel model = parseShapeModel(args.model);
  if (model != host::ShapeModel::kCosserat && (args.command != "pose" || args.no_gravity ||
                                               !args.gravity.empty() || !args.tip_force.empty())) {
    throw UsageError("--command, --no-gravity, --gravity and --tip-force need --model cosserat");
  }
  host::mechanics::CosseratOptions rod = ik::ikCosseratOptions();
  if (args.no_gravity) rod.gravity_mps2.setZero();
  if (!args.gravity.empty()) rod.gravity_mps2 = vector3(args.gravity, "--gravity");
  if (!args.tip_force.empty()) rod.tip_force_N = vector3(args.tip_force, "--tip-force");
  const ik::CosseratCommand command = args.command == "tendons"
                                          ? ik::CosseratCommand::kDisplacements
                                          : ik::CosseratCommand::kConfiguration;
  return ik::makeSolver(robot, model, command, options, rod);
}

std::string poseCommand(const RobotConfig& robot, const Pose& pose) {
  std::string text = "pose";
  char value[32];
  for (int i = 0; i < robot.segment_count; ++i) {
    std::snprintf(value, sizeof value, " %.2f %.2f", pose.theta1_rad[i] * kDeg,
                  pose.theta2_rad[i] * kDeg);
    text += value;
  }
  return text;
}

nlohmann::json ikJson(const host::RobotDescription& robot, const host::ik::IkResult& r,
                      bool configuration) {
  namespace ik = host::ik;
  nlohmann::json j;
  j["status"] = ik::ikStatusName(r.status);
  j["message"] = r.message;
  if (r.status == ik::IkStatus::kUnreachable) {
    j["nearest_mm"] = {r.nearest_mm.x(), r.nearest_mm.y(), r.nearest_mm.z()};
    j["nearest_distance_mm"] = r.nearest_distance_mm;
  }
  if (!r.ok()) return j;
  if (configuration) j["pose_command"] = poseCommand(robot.core, r.pose);
  for (int i = 0; i < robot.segmentCount(); ++i) {
    nlohmann::json seg;
    if (configuration)
      seg = {{"theta1_deg", r.pose.theta1_rad[i] * kDeg},
             {"theta2_deg", r.pose.theta2_rad[i] * kDeg}};
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const ServoTarget& t = r.report.servos.servo[i][k];
      seg["tendons"].push_back({{"channel", robot.core.segments[i].tendons[k].servo.channel},
                                {"pull_mm", r.report.pulls.pull_mm[i][k]},
                                {"servo_deg", t.angle_deg},
                                {"ticks", t.ticks},
                                {"limit", limitName(t.limit)}});
    }
    j["segments"].push_back(seg);
  }
  j["tip_mm"] = {r.tip.position_mm.x(), r.tip.position_mm.y(), r.tip.position_mm.z()};
  j["tip_axis"] = {r.tip.axis.x(), r.tip.axis.y(), r.tip.axis.z()};
  j["residual_mm"] = r.position_error_mm;
  j["direction_error_deg"] = r.direction_error_rad * kDeg;
  j["goal_value"] = r.goal_value;
  j["constraints"] = {{"feasible", r.report.feasible},
                      {"over_limit", r.report.over_limit},
                      {"held_at_lower_limit", r.report.held},
                      {"slack", r.report.slack},
                      {"lowest_backbone_z_mm", r.report.min_z_mm}};
  j["solver"] = {
      {"iterations", r.iterations}, {"starts", r.starts}, {"evaluations", r.evaluations}};
  nlohmann::json jac = nlohmann::json::array();
  for (int row = 0; row < r.jacobian.rows(); ++row) {
    nlohmann::json line = nlohmann::json::array();
    for (int col = 0; col < r.jacobian.cols(); ++col) line.push_back(r.jacobian(row, col));
    jac.push_back(line);
  }
  j["jacobian"] = jac;
  return j;
}

void printIk(const host::RobotDescription& robot, const host::ik::IkResult& r, bool configuration) {
  std::printf("%s\n", r.message.c_str());
  if (!r.ok()) return;
  for (int i = 0; i < robot.segmentCount(); ++i) {
    if (configuration) {
      std::printf("segment %d: theta1 %7.2f deg  theta2 %7.2f deg\n", i + 1,
                  r.pose.theta1_rad[i] * kDeg, r.pose.theta2_rad[i] * kDeg);
    } else {
      std::printf("segment %d:\n", i + 1);
    }
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const ServoTarget& t = r.report.servos.servo[i][k];
      std::printf("  tendon %d (ch %2d): pull %7.3f mm  servo %6.2f deg  %4u ticks%s\n", k,
                  robot.core.segments[i].tendons[k].servo.channel, r.report.pulls.pull_mm[i][k],
                  t.angle_deg, t.ticks,
                  t.limit == kClampedHigh  ? "  CLAMPED (max)"
                  : t.limit == kClampedLow ? "  held at the lower limit"
                                           : "");
    }
  }
  const Eigen::Vector3d& p = r.tip.position_mm;
  const Eigen::Vector3d& a = r.tip.axis;
  std::printf("tip      %9.3f %9.3f %9.3f   axis %7.4f %7.4f %7.4f\n", p.x(), p.y(), p.z(), a.x(),
              a.y(), a.z());
  std::printf("residual %.4f mm", r.position_error_mm);
  if (r.direction_error_rad > 0) std::printf(", direction %.4f deg", r.direction_error_rad * kDeg);
  std::printf(
      "\nconstraints: servo limits ok, %d tendon%s held at the lower limit, %d slack, lowest "
      "backbone point z = %.3f mm\n",
      r.report.held, r.report.held == 1 ? "" : "s", r.report.slack, r.report.min_z_mm);
  if (configuration) std::printf("command: %s\n", poseCommand(robot.core, r.pose).c_str());
}

}  // namespace endo::tool
