/**
 * @file robot_description.hpp
 * @brief A robot description file (TOML), loaded and validated.
 *
 * The file is the single source of truth for a robot: the portable core's RobotConfig (what
 * the firmware needs) plus what only the host models need (disc size and mass, backbone
 * stiffness, the bill of materials). See robots/endo.toml for the format, with comments.
 */
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "endo/core/robot_config.h"

namespace endo::host {

/// A load or validation failure; what() reads "FILE: FIELD: what is wrong".
class DescriptionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/**
 * Backbone stiffness of one segment, as the mechanics model uses it (SI-ish units: N, mm).
 * Either derived from the ligament geometry and material, or given directly in the file.
 */
struct BackboneStiffness {
  double youngs_modulus_mpa = 0;   ///< E, N/mm^2
  double shear_modulus_mpa = 0;    ///< G, N/mm^2
  double area_mm2 = 0;             ///< A, load-bearing cross-section
  double bending_inertia_mm4 = 0;  ///< I about either bending axis (Ixx = Iyy assumed)
  double polar_inertia_mm4 = 0;    ///< J, torsion constant
  /// E*I in N mm^2
  double bendingStiffness() const { return youngs_modulus_mpa * bending_inertia_mm4; }
  /// G*J in N mm^2
  double torsionStiffness() const { return shear_modulus_mpa * polar_inertia_mm4; }
  /// E*A in N
  double axialStiffness() const { return youngs_modulus_mpa * area_mm2; }
  /// G*A in N
  double shearStiffness() const { return shear_modulus_mpa * area_mm2; }
};

/// Per-segment data only the host models need.
struct SegmentPhysics {
  double disc_diameter_mm = 0;
  double disc_mass_g = 0;
  BackboneStiffness backbone;
  std::string backbone_source;  ///< "ligaments" or "direct", for reports
};

/// One line of the bill of materials.
struct BomItem {
  std::string part;
  std::string quantity;
  double cost = 0;  ///< in the file's currency
};

/**
 * Corrections of one tendon, as a calibration finds them (robot file: arrays of one value per
 * tendon in a segment's [segment.model] table). The defaults reproduce the uncalibrated model.
 */
struct TendonCorrection {
  /// Tendon displacement at the servo zero, mm: positive = already pulled in (pretension),
  /// negative = slack to take up. Added to every commanded displacement.
  double zero_offset_mm = 0;
  /// Axial compliance: stretch per newton of tension, mm/N (0: inextensible).
  double compliance_mm_per_N = 0;
  /// Tension the tendon keeps at its zero (before any pull), N.
  double pretension_N = 0;
  /// Where the hole really is: added to the tendon's nominal angle, deg.
  double angle_offset_deg = 0;
  /// Added to the tendon's nominal radial offset, mm.
  double radial_offset_mm = 0;
};

/**
 * Model corrections of one segment (robot file: [segment.model]). Defaults: none.
 */
struct SegmentCorrection {
  double bending_stiffness_scale = 1;  ///< multiplies EI
  double axial_stiffness_scale = 1;    ///< multiplies EA (and GA)
  double torsion_stiffness_scale = 1;  ///< multiplies GJ
  /// Tendon friction along this segment's routing (capstan-like coefficient per radian of
  /// wrap, direction-dependent with the sign of the last motion); 0: frictionless.
  double friction_coefficient = 0;
  std::vector<TendonCorrection> tendons;  ///< one per tendon of the segment
};

/**
 * Where the robot sits in a measurement frame (robot file: [tracker]): the base pose in the
 * tracker's frame and the marker (tool) offset in the tip frame. Identity by default.
 */
struct TrackerPlacement {
  double base_position_mm[3] = {0, 0, 0};  ///< robot base origin in the tracker frame
  /// Rotation tracker_R_base as a rotation vector (axis * angle), deg.
  double base_rotation_deg[3] = {0, 0, 0};
  double marker_offset_mm[3] = {0, 0, 0};  ///< measured point in the tip frame
};

/// A loaded, validated robot description.
struct RobotDescription {
  std::string name;
  std::string source_path;                  ///< file it was read from
  RobotConfig core{};                       ///< what the portable core and firmware use
  std::vector<SegmentPhysics> physics;      ///< one per segment
  std::string default_mapping = "paper";    ///< "paper" or "cc"
  double servo_psi_max_deg = 180;           ///< usable servo rotation used by eq. (1)
  std::vector<bool> pulley_radius_derived;  ///< per segment: radius came from eq. (1)
  std::string currency = "GBP";
  std::vector<BomItem> bom;
  /// Model corrections per segment (calibration); empty tendons vectors mean no correction.
  std::vector<SegmentCorrection> corrections;
  /// Gravity direction in the robot base frame (unit vector; robots hang, stand or lie).
  double gravity_direction[3] = {0, 0, -1};
  TrackerPlacement tracker;

  int segmentCount() const { return core.segment_count; }
  /// Sum of the segment lengths (straight spine, base plate to tip face), mm.
  double spineLength_mm() const;
};

/// Loads and validates a robot file; throws DescriptionError naming file, field and problem.
RobotDescription loadRobotDescription(const std::string& path);

/// Parses a robot description from text (path is only used in messages).
RobotDescription parseRobotDescription(const std::string& text, const std::string& path);

/// Path of the default ENDO description shipped with the toolkit (robots/endo.toml).
std::string defaultRobotPath();

}  // namespace endo::host
