/**
 * @file common.hpp
 * @brief Helpers shared by the `endo` subcommands.
 */
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"
#include "exit_codes.hpp"

namespace endo::tool {

/**
 * Adds the robot file option every robot-using command takes: `--robot FILE`, with a
 * positional `ROBOT_FILE` accepted as an alias. Empty (neither given) means the default ENDO
 * (robots/endo.toml, or $ENDO_ROBOT); pass the string to loadRobot().
 */
CLI::Option* addRobotOption(CLI::App* cmd, std::string& path);

/// Loads the robot file, or the default ENDO description when path is empty.
host::RobotDescription loadRobot(const std::string& path);

/// "paper" / "cc" -> Mapping; throws CLI::ValidationError-like std::invalid_argument otherwise.
Mapping parseMapping(const std::string& name);

/// "cc" / "pcc" / "cosserat" -> ShapeModel.
host::ShapeModel parseShapeModel(const std::string& name);

/// One line naming the model, the mapping and (Cosserat) gravity, for reports and titles.
std::string describeModel(const host::ExplorationOptions& options);

/**
 * Builds a pose from per-segment angle lists (degrees unless radians is set). One value for
 * several segments is not guessed: the lists must have one entry per segment.
 */
Pose poseFromAngles(const host::RobotDescription& robot, const std::vector<double>& theta1,
                    const std::vector<double>& theta2, bool radians);

/**
 * Refuses a non-finite result: a NaN or infinity is never printed as an answer. Throws
 * std::runtime_error (exit kExitFailed) naming `what` (e.g. "segment 2 servo 1 angle").
 */
void requireFinite(double value, const std::string& what);
/// As above, for each coordinate of a vector.
void requireFinite(const Eigen::Vector3d& value, const std::string& what);

/// Prints the `endo design` report as text or JSON.
void printDesign(const host::RobotDescription& robot, bool json);

}  // namespace endo::tool
