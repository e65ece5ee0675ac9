/**
 * @file firmware_config.hpp
 * @brief Turns a robot description into the C++ header the firmware compiles, so the board's
 * numbers come from the same robot file as the host's (no second hand-kept copy).
 *
 * The header defines, in flash (ENDO_PROGMEM), the `const endo::RobotConfig` and the same robot
 * as a `const endo::BoardConfig` in the board's integer units (endo::boardConfig() of it, the
 * one conversion: the controller runs on that one, without float), and the file's default
 * mapping. The library ships the default ENDO one as src/endo/firmware/default_robot.h;
 * a test regenerates it from robots/endo.toml and fails when the two differ.
 */
#pragma once

#include <string>

#include "endo/host/robot_description.hpp"

namespace endo::host {

/// How the generated header names things.
struct FirmwareConfigOptions {
  std::string variable = "kEndoRobot";                 ///< the RobotConfig constant
  std::string board_variable = "kEndoBoard";           ///< the BoardConfig constant
  std::string mapping_variable = "kEndoRobotMapping";  ///< its default mapping
  std::string guard = "ENDO_FIRMWARE_DEFAULT_ROBOT_H";
  std::string source_name;  ///< shown in the header's comment (default: the file's name)
};

/**
 * Generates the header text. Deterministic: the same description always gives the same bytes.
 * Floats are written with 9 significant digits, so the firmware gets the host's exact values.
 * Throws DescriptionError when the robot cannot fit the firmware (more than 16 PWM channels,
 * a robot endo::boardConfig() refuses, or more segments/tendons than an AVR build holds
 * without raising ENDO_MAX_SEGMENTS / ENDO_MAX_TENDONS, which the header then checks with
 * #error).
 */
std::string firmwareConfigHeader(const RobotDescription& robot,
                                 const FirmwareConfigOptions& options = {});

}  // namespace endo::host
