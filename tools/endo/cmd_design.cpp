// endo design: build parameters a builder can follow.
#include "commands.hpp"
#include "common.hpp"

namespace endo::tool {

void addDesignCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("design",
                                 "Derived build parameters: pulley radii (eq. 1), pulls, servo "
                                 "ranges, tendon lengths, bill of materials");
  auto robot_path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  addRobotOption(cmd, *robot_path);
  cmd->add_flag("--json", *json, "Print JSON instead of text");
  cmd->callback([robot_path, json] {
    const host::RobotDescription robot = loadRobot(*robot_path);
    printDesign(robot, *json);
  });
}

}  // namespace endo::tool
