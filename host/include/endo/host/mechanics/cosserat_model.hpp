/**
 * @file cosserat_model.hpp
 * @brief The Cosserat model's parameters as one value type, with the robot file's calibrated
 *        corrections applied, so a fitter can perturb them without re-parsing a file.
 *
 * buildCosseratModel() turns a RobotDescription into a CosseratModel: per segment the gap and
 * disc geometry, the backbone stiffness with its scales, disc mass and tendon friction; per
 * tendon the body-frame hole position with its angle and radial offsets, the zero offset, the
 * tendon's own compliance and its pretension (as the equivalent pull); and the gravity
 * direction in the base frame. solveTensions() / solveDisplacements() (cosserat.hpp) take it
 * directly. Every field is in the units of its name; see docs/mechanics.md section 1.
 */
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#include "endo/core/robot_config.h"
#include "endo/host/robot_description.hpp"

namespace endo::host::mechanics {

/// Largest number of tendons of a robot (all segments).
constexpr int kMaxTotalTendons = kMaxSegments * kMaxTendons;

/// One segment of the Cosserat model.
struct CosseratSegment {
  int discs = 0;                                  ///< disc_count (one flexible gap below each)
  double gap_mm = 0;                              ///< free ligament length of a gap
  double disc_mm = 0;                             ///< rigid disc height
  Eigen::Vector3d kse = Eigen::Vector3d::Zero();  ///< diag(GA, GA, EA) with the axial scale, N
  /// diag(EI, EI, GJ) with the bending and torsion scales, N mm^2
  Eigen::Vector3d kbt = Eigen::Vector3d::Zero();
  double disc_mass_g = 0;           ///< mass of one disc
  double rim_radius_mm = 0;         ///< disc radius (rim clearance check)
  double friction_coefficient = 0;  ///< capstan coefficient per rad of wrap in this segment
};

/// One tendon of the Cosserat model (stored segment by segment).
struct CosseratTendon {
  int segment = 0;  ///< segment where it ends
  int index = 0;    ///< tendon index within that segment
  /// Hole position in the body frame, r (cos beta, sin beta, 0), corrections applied, mm.
  Eigen::Vector3d r_mm = Eigen::Vector3d::Zero();
  double rest_length_mm = 0;    ///< straight path length, base plate to its anchor disc
  double zero_offset_mm = 0;    ///< added to every commanded displacement
  double stretch_mm_per_N = 0;  ///< the tendon's own axial compliance
  /// Pull that gives the tendon its pretension on the straight, unloaded spine, mm (added to
  /// every commanded displacement; 0 without pretension).
  double pretension_pull_mm = 0;
  /// d(path shortening)/d(tension) of this tendon alone on the straight spine plus its stretch,
  /// mm/N: the scale of the complementarity rows and the cold guess.
  double compliance_mm_per_N = 0;
};

/// Parameters of the Cosserat model of one robot (no loads: those are CosseratOptions).
struct CosseratModel {
  int segment_count = 0;
  std::array<CosseratSegment, kMaxSegments> segments{};
  int tendon_count = 0;
  std::array<CosseratTendon, kMaxTotalTendons> tendons{};
  /// Tendons crossing segment j are [first_tendon[j], tendon_count): they end at j or beyond.
  std::array<int, kMaxSegments + 1> first_tendon{};
  /// Rotation from the world-standard mounting (gravity along -Z of the base) to the robot's:
  /// the smallest rotation taking -e3 to RobotDescription::gravity_direction (identity by
  /// default). Solves apply it to the base-frame gravity of CosseratOptions.
  Eigen::Matrix3d mounting = Eigen::Matrix3d::Identity();
};

/**
 * Builds the model of a description with its corrections applied (angle and radial offsets,
 * stiffness scales, zero offsets, tendon compliance, pretension, friction, gravity direction).
 * The description must pass validateForCosserat().
 */
CosseratModel buildCosseratModel(const RobotDescription& desc);

/**
 * Checks that a description can be solved (counts, positive lengths and stiffness, usable
 * corrections).
 * @return empty string when usable, otherwise "FIELD: what is wrong".
 */
std::string validateForCosserat(const RobotDescription& desc);

/**
 * Checks a (possibly perturbed) model: positive stiffness and lengths, finite values,
 * non-negative masses, compliances and friction.
 * @return empty string when usable, otherwise "FIELD: what is wrong".
 */
std::string validateCosseratModel(const CosseratModel& model);

/**
 * Rest (straight, unloaded) path length of tendon `tendon` of segment `segment`: the sum of
 * the lengths of segments 0..segment, mm.
 */
double restTendonLength_mm(const RobotDescription& desc, int segment);

}  // namespace endo::host::mechanics
