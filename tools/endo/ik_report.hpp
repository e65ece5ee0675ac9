/**
 * @file ik_report.hpp
 * @brief What `endo ik` and `endo path` print about an IK answer: the configuration, the
 *        servo angles and ticks it commands (as `endo fk` prints them), the predicted tip.
 */
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "endo/host/ik/ik.hpp"

namespace endo::tool {

/// Options every IK command shares (`endo ik`, `endo path`).
struct IkArgs {
  std::string robot_path;
  std::string model = "cc";
  std::string mapping;  ///< empty: the robot file's
  std::string goal = "closest";
  std::string command = "pose";  ///< Cosserat: pose (through the mapping) or tendons
  std::vector<double> from;      ///< theta1 theta2 per segment, deg (the firmware's pose order)
  double tolerance_mm = 0.05;
  bool no_gravity = false;
  std::vector<double> gravity;    ///< m/s^2
  std::vector<double> tip_force;  ///< N
};

/// Adds the shared options to a command.
void addIkOptions(CLI::App* cmd, IkArgs& args);

/// A solver for the parsed options (throws UsageError for bad combinations).
host::ik::IkSolver makeSolverFromArgs(const host::RobotDescription& robot, const IkArgs& args);

/// The bending chart vector of --from (empty optional when not given).
bool fromPose(const host::RobotDescription& robot, const IkArgs& args, Pose& pose);

/// "pose t1 t2 t1 t2 ..." in degrees with two decimals: the firmware's pose command.
std::string poseCommand(const RobotConfig& robot, const Pose& pose);

/// The answer as JSON (status, message, configuration, tendons, tip, residual, constraints).
nlohmann::json ikJson(const host::RobotDescription& robot, const host::ik::IkResult& result,
                      bool configuration);

/// The answer as text on stdout.
void printIk(const host::RobotDescription& robot, const host::ik::IkResult& result,
             bool configuration);

}  // namespace endo::tool
