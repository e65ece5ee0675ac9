// endo ik: the command whose predicted tip is a target (and, optionally, points along a
// direction), under the cc, pcc or Cosserat model; host/include/endo/host/ik, docs/ik.md.
#include <cstdio>

#include "commands.hpp"
#include "common.hpp"
#include "exit_codes.hpp"
#include "ik_report.hpp"

namespace endo::tool {

namespace {

struct IkCommandArgs {
  IkArgs ik;
  std::vector<double> to, direction;
  bool json = false;
};

int runIk(const IkCommandArgs& args) {
  const host::RobotDescription robot = loadRobot(args.ik.robot_path);
  host::ik::IkSolver solver = makeSolverFromArgs(robot, args.ik);
  host::ik::IkTarget target;
  target.position_mm = {args.to[0], args.to[1], args.to[2]};
  if (!args.direction.empty()) {
    const Eigen::Vector3d d(args.direction[0], args.direction[1], args.direction[2]);
    if (!(d.norm() > 1e-9)) throw UsageError("--direction must not be zero");
    target.direction = d;
  }
  const bool configuration = !(args.ik.model == "cosserat" && args.ik.command == "tendons");
  Pose from{};
  host::ik::IkResult result;
  if (fromPose(robot, args.ik, from)) {
    if (!configuration) throw UsageError("--from is a pose: not with --command tendons");
    result = solver.solveFrom(target, host::ik::bendingFromPose(robot.core, from));
  } else {
    result = solver.solve(target);
  }
  if (args.json) {
    nlohmann::json j = ikJson(robot, result, configuration);
    j["robot"] = robot.name;
    j["model"] = args.ik.model;
    j["mapping"] = mappingName(
        parseMapping(args.ik.mapping.empty() ? robot.default_mapping : args.ik.mapping));
    j["goal"] = args.ik.goal;
    j["target_mm"] = args.to;
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("Robot: %s, model %s, goal %s\n", robot.name.c_str(), args.ik.model.c_str(),
                args.ik.goal.c_str());
    printIk(robot, result, configuration);
  }
  if (!result.ok()) {
    std::fprintf(stderr, "endo: ik: %s\n", result.message.c_str());
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace

void addIkCommand(CLI::App& app) {
  auto args = std::make_shared<IkCommandArgs>();
  auto* cmd = app.add_subcommand("ik",
                                 "Inverse kinematics: the pose (or tendon pulls) whose predicted "
                                 "tip is a target; exit 1 when unreachable "
                                 "(naming the nearest reachable point) or when the solver fails");
  cmd->add_option("--to", args->to, "Target tip position, mm (x y z, base frame)")
      ->expected(3)
      ->required();
  cmd->add_option("--direction", args->direction,
                  "Target pointing direction of the tip (x y z, any length)")
      ->expected(3);
  cmd->add_flag("--json", args->json, "Print JSON (with the Jacobian at the answer)");
  addIkOptions(cmd, args->ik);
  cmd->callback([args] {
    const int code = runIk(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace endo::tool
