// endo firmware-config: the firmware's robot header, generated from a robot description.
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "endo/host/firmware_config.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::tool {

void addFirmwareConfigCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("firmware-config",
                                 "Generate the firmware's robot header (as "
                                 "src/endo/firmware/default_robot.h) from a robot file");
  auto robot_path = std::make_shared<std::string>();
  auto out_path = std::make_shared<std::string>();
  auto options = std::make_shared<host::FirmwareConfigOptions>();
  addRobotOption(cmd, *robot_path);
  cmd->add_option("--out,-o", *out_path, "Write the header here (default: standard output)");
  cmd->add_option("--name", options->variable, "Name of the RobotConfig constant")
      ->capture_default_str();
  cmd->add_option("--board-name", options->board_variable,
                  "Name of the BoardConfig constant (the robot in the board's integer units)")
      ->capture_default_str();
  cmd->add_option("--mapping-name", options->mapping_variable,
                  "Name of the default-mapping constant")
      ->capture_default_str();
  cmd->add_option("--guard", options->guard, "Include guard macro")->capture_default_str();
  cmd->callback([robot_path, out_path, options] {
    const host::RobotDescription robot = loadRobot(*robot_path);
    const std::string header = host::firmwareConfigHeader(robot, *options);
    if (out_path->empty()) {
      std::fwrite(header.data(), 1, header.size(), stdout);
      return;
    }
    std::ofstream out(*out_path, std::ios::binary);
    out << header;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + *out_path);
    std::fprintf(stderr, "endo: wrote %s (%s)\n", out_path->c_str(), robot.name.c_str());
  });
}

}  // namespace endo::tool
