/**
 * @file parameters.hpp
 * @brief The parameters a calibration can fit: name, group, unit, bounds, how to read and write
 *        them on a RobotDescription, and the robot-file key they are written to.
 *
 * Groups (endo calibrate --fit): zeros, angles, radii, compliance, stiffness, torsion, friction,
 * base, marker, gravity. Which of them a model uses: every model uses zeros, angles, radii,
 * compliance, stiffness (axial_stiffness_scale; Cosserat also bending), base and marker;
 * torsion, friction and gravity act in the Cosserat model only (the registry refuses them for
 * the others, so a fit never reports a parameter no model could see as "found").
 */
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host::calibration {

/// One fittable scalar.
struct Parameter {
  std::string name;    ///< e.g. "segment[2].tendon[1].zero_offset_mm" (1-based indices)
  std::string group;   ///< e.g. "zeros"
  std::string unit;    ///< "mm", "deg", "mm/N", "" (scales)
  double lower = 0;    ///< bound
  double upper = 0;    ///< bound
  double step = 1e-4;  ///< finite-difference step, in the parameter's unit
  std::function<double(const RobotDescription&)> get;
  std::function<void(RobotDescription&, double)> set;
  /// Where it is written: table "segment.model" (with segment), "tracker" or "model".
  std::string table;
  int segment = -1;    ///< 0-based segment for table "segment.model"
  std::string key;     ///< TOML key, e.g. "tendon_zero_offset_mm"
  int element = -1;    ///< index in the key's array, -1 for a scalar
  int array_size = 0;  ///< length of the key's array
};

/// All group names, in the order docs/calibration.md lists them.
std::vector<std::string> parameterGroups();

/// The kind of motion that determines a group's parameters (for the identifiability report).
std::string motionThatDetermines(const std::string& group);

/// Makes RobotDescription::corrections hold one entry per segment and per tendon.
void ensureCorrections(RobotDescription& robot);

/**
 * The parameters of the given groups for a robot and model, in a fixed order.
 * @throws std::invalid_argument for an unknown group, or a group the model does not use
 */
std::vector<Parameter> parameterRegistry(const RobotDescription& robot, ShapeModel model,
                                         const std::vector<std::string>& groups);

/// Splits "zeros,angles" into groups (whitespace ignored, duplicates removed).
std::vector<std::string> parseGroups(const std::string& list);

}  // namespace endo::host::calibration
