/**
 * @file mapping.h
 * @brief Configuration (theta1, theta2 per segment) -> tendon pulls, two ways.
 *
 * - Mapping::kPaper reproduces the ENDO paper's control model (Clark, Mathivannan, Rojas,
 *   section "Control System"): boundary and between-boundary actuation, the smoothed square
 *   wave and the progressive-segment compensation.
 * - Mapping::kConstantCurvature is the exact constant-curvature tendon mapping: continuous in
 *   theta1, every tendon considered, with the coupling through proximal segments.
 *
 * Our reading of the paper's loose units (tested against hand computations in
 * tests/core/test_mapping.cpp):
 * - theta2 is the bending angle of the whole segment; it is shared equally by the segment's
 *   gaps, so each gap (sub-segment of the paper's figure) bends by theta2 / gaps.
 * - L is the free tendon length across one gap at rest (robot file: gap_mm); D is the distance
 *   from the pulled tendon to the opposite one, the disc's pivot edge: D = 2 * offset_mm. That
 *   is the only reading under which eqs. (2)-(3) close: the opposite tendon keeps length L on a
 *   circle of radius R + D, the pulled one lies on radius R.
 * - Per gap, the pulled tendon shortens by L - L1 = 2 D sin(theta2_gap / 2); its two
 *   neighbours by L - L2,4 = 0.5 (L - L1). A segment's pull S is the sum over its gaps.
 * - In the smoothed square wave, "L" is that full boundary pull S: the two tendons bounding
 *   theta1's sector pull S atan(4 cos phi) / atan(4) (the one at the sector's start) and
 *   S atan(4 sin phi) / atan(4) (the one at its end), phi being theta1 reduced into the
 *   sector and scaled to [0, pi/2] (for ENDO's four tendons this is the quadrant itself).
 * - Progressive compensation is applied per tendon position k, literally as printed:
 *   psi_i,k = S_i,k + sum_{j<i} psi_j,k. Note that it compounds (psi_3 = S_3 + S_2 + 2 S_1),
 *   whereas eq. (1) sizes pulleys for S_1 + S_2 + S_3; the servo layer clamps and reports
 *   what the pulleys cannot reach. The constant-curvature mapping does not compound.
 * - A negative theta2 is read as bending by |theta2| towards theta1 + pi.
 *
 * Both mappings compute in integers (fixed_point.h): angles in binary-angle units, pulls in
 * micrometres, sin and the smoothed wave from tables. Against the float formulas they are
 * within a few micrometres (tests/core/test_mapping.cpp); against a servo tick on ENDO's
 * smallest pulley (about 46 um) that is nothing. The board runs them in 2 ms where float took
 * 6.7 ms, and the host calls the same code, so its predictions are the board's numbers.
 */
#ifndef ENDO_CORE_MAPPING_H
#define ENDO_CORE_MAPPING_H

#include "fixed_point.h"
#include "robot_config.h"

namespace endo {

/// Which model turns a configuration into tendon pulls.
enum class Mapping : uint8_t {
  kPaper = 0,             ///< the ENDO paper's model, reproduced exactly
  kConstantCurvature = 1  ///< exact constant-curvature tendon displacements
};

/// Result of a mapping call.
enum class MappingStatus : uint8_t {
  kOk = 0,
  kBadSegmentCount,      ///< segment_count outside 1..kMaxSegments
  kBadTendonCount,       ///< a segment has fewer than 3 or more than kMaxTendons tendons
  kUnequalTendonCounts,  ///< paper mapping: every segment needs the same tendon layout
  kBadGeometry           ///< a tendon offset outside (0, 65.5] mm or a bend beyond pi
};

/// Human-readable name of a mapping ("paper", "cc").
const char* mappingName(Mapping mapping);

// --- The mappings in integers: what the board runs, and what the host predicts with -------

/// A tendon as the integer mappings see it.
struct TendonGeometry {
  BinaryAngle angle;   ///< angle about the spine axis
  uint16_t offset_um;  ///< radial distance from the spine axis
};

/// A segment as the integer mappings see it.
struct SegmentGeometry {
  uint8_t gap_count;                    ///< gaps that bend (one below each disc)
  int32_t half_gap_reciprocal_q24;      ///< 2^24 / (2 gap_count), rounded
  uint8_t tendon_count;                 ///< tendons ending at this segment
  BinaryAngle max_bend;                 ///< largest theta2 (max_bend_rad)
  TendonGeometry tendons[kMaxTendons];  ///< sorted by angle, increasing
};

/// The robot's geometry in the units of the integer mappings (73 bytes for ENDO).
struct RobotGeometry {
  uint8_t segment_count;
  SegmentGeometry segments[kMaxSegments];
};

/// A configuration in binary angles (fixed_point.h).
struct FixedPose {
  BinaryAngle theta1[kMaxSegments];  ///< bending direction (wraps)
  int32_t theta2[kMaxSegments];      ///< bending angle, -pi..pi (negative: towards theta1 + pi)
};

/// Tendon pull per tendon in micrometres; positive shortens (pulls) the tendon.
struct TendonPullsUm {
  int32_t pull_um[kMaxSegments][kMaxTendons];
};

/**
 * Converts a robot description into the integer mappings' geometry: angles rounded to
 * binary angles, offsets to micrometres. Checks the counts every mapping relies on and the
 * ranges the integer arithmetic is exact for.
 */
MappingStatus robotGeometry(const RobotConfig& robot, RobotGeometry& out);

/// Converts a pose: every angle rounded to the nearest binary-angle unit (9.6e-5 rad).
FixedPose fixedPose(const Pose& pose);

/**
 * Paper's per-segment pulls S (eqs. 2-5 and the smoothed wave) of one segment on its own,
 * before progressive compensation, in micrometres (others untouched). theta1 within one
 * binary-angle unit of a tendon's direction counts as on it (the boundary case).
 */
void paperSegmentPulls(const SegmentGeometry& segment, BinaryAngle theta1, int32_t theta2,
                       int32_t pull_um[kMaxTendons]);

/**
 * Paper's boundary factor in Q16: gaps * 2 sin(theta2 / (2 gaps)), so that the full boundary
 * pull of a tendon at offset r is S = 2 r * factor (eq. 4 summed over the gaps).
 */
int32_t paperBoundaryFactorQ16(const SegmentGeometry& segment, int32_t theta2);

/**
 * Paper's mapping for the whole robot in micrometres, with progressive compensation
 * psi_i = S_i + sum_{j<i} psi_j per tendon position.
 */
MappingStatus paperTendonPulls(const RobotGeometry& robot, const FixedPose& pose,
                               TendonPullsUm& out);

/**
 * Constant-curvature mapping in micrometres: tendon k of segment i shortens by
 * sum_{j<=i} r_k theta2_j cos(theta1_j - beta_k).
 */
MappingStatus ccTendonPulls(const RobotGeometry& robot, const FixedPose& pose, TendonPullsUm& out);

/// Dispatches to the paper or the constant-curvature mapping.
MappingStatus tendonPulls(Mapping mapping, const RobotGeometry& robot, const FixedPose& pose,
                          TendonPullsUm& out);

// --- The same mappings with float units at the edges, for the host ------------------------
// Each converts its inputs with robotGeometry() and fixedPose(), runs the integer mapping and
// converts the pulls to mm, so the host's numbers are the board's numbers.

/// Paper's per-segment pulls S in mm (see the integer overload).
void paperSegmentPulls(const SegmentConfig& segment, float theta1_rad, float theta2_rad,
                       float pull_mm[kMaxTendons]);

/// Paper's full boundary pull S of tendon k of a segment bent by theta2, in mm.
float paperBoundaryPull_mm(const SegmentConfig& segment, uint8_t tendon, float theta2_rad);

/// Paper's mapping for the whole robot, in mm.
MappingStatus paperTendonPulls(const RobotConfig& robot, const Pose& pose, TendonPulls& out);

/// Constant-curvature mapping for the whole robot, in mm. Negative values lengthen the tendon.
MappingStatus ccTendonPulls(const RobotConfig& robot, const Pose& pose, TendonPulls& out);

/// Dispatches to paperTendonPulls or ccTendonPulls.
MappingStatus tendonPulls(Mapping mapping, const RobotConfig& robot, const Pose& pose,
                          TendonPulls& out);

/// Checks the counts every mapping relies on.
MappingStatus checkCounts(const RobotConfig& robot);

/// Reduces an angle into [0, 2 pi).
float wrapAngle_rad(float angle_rad);

}  // namespace endo

#endif  // ENDO_CORE_MAPPING_H
