/**
 * @file base_plane.h
 * @brief The paper's base-plane rule: a motion whose spine would dip below the base is skipped.
 *
 * One rule for the host's workspace exploration and the WorkspaceExploration sketch: the
 * constant-curvature backbone of the commanded configuration, sampled at kBasePlaneSamples
 * points per segment, must not go below z = 0 by more than basePlaneTolerance_mm(). Float
 * arithmetic, so the board computes exactly what the host predicts.
 */
#ifndef ENDO_CORE_BASE_PLANE_H
#define ENDO_CORE_BASE_PLANE_H

#include "robot_config.h"

namespace endo {

/// Points per segment at which the backbone is checked against the base plane.
const uint8_t kBasePlaneSamples = 16;

/**
 * Lowest z of the constant-curvature backbone (mm, <= 0: the base itself is at z = 0), from
 * the base to the tip, each segment an arc of its length bent by theta2 towards theta1.
 * @param segment_count      segments, base first
 * @param segment_length_mm  each segment's straight length (segmentLength_mm())
 * @param pose               the commanded configuration
 * @param samples            points per segment (kBasePlaneSamples for the rule)
 */
float lowestBackboneZ_mm(uint8_t segment_count, const float segment_length_mm[], const Pose& pose,
                         uint8_t samples);

/**
 * How far below z = 0 a backbone point may be and still only touch the base: 1e-5 of the
 * spine's length (1.5 um on ENDO). A bend that ends exactly on the plane (three 60 deg bends
 * towards 0 deg) comes out 2-8e-6 mm below it from the rounding of float angles (6e-8 rad
 * each, times a 150 mm lever); that is touching, not crossing.
 */
float basePlaneTolerance_mm(uint8_t segment_count, const float segment_length_mm[]);

/**
 * The rule: true when the backbone goes below the base plane (beyond the tolerance).
 * @param lowest_z_mm  if not null, receives lowestBackboneZ_mm() with kBasePlaneSamples
 */
bool crossesBasePlane(uint8_t segment_count, const float segment_length_mm[], const Pose& pose,
                      float* lowest_z_mm);

}  // namespace endo

#endif  // ENDO_CORE_BASE_PLANE_H
