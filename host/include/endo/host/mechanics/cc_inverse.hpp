/**
 * @file cc_inverse.hpp
 * @brief Constant curvature from tendon displacements: the inverse of the exact CC mapping,
 *        with slack. The fast baseline the calibration scores the other models against.
 *
 * The exact CC mapping (mapping.h) shortens tendon k of segment i by
 * q_ik = r_k (C_i . d_k), d_k = (cos beta_k, sin beta_k), where
 * C_i = sum_{j<=i} theta2_j (cos theta1_j, sin theta1_j) is the cumulative bend vector of the
 * segments the tendon crosses (the CC FK has no twist, so holes keep their angles). Given the
 * pulls, each segment's tendons constrain its own C_i (2 unknowns, >= 3 tendons).
 *
 * A tendon can only pull: its path may be shorter than the tendon (slack), never longer, so the
 * constraints are r_k (C_i . d_k) >= q_ik. Among the bends that satisfy them all, the one the
 * elastic backbone takes is the least bent: the minimiser of |C_i - C_{i-1}|^2 (segment i's own
 * bend) over that convex polygon, found exactly (the optimum is the origin, a projection onto
 * one constraint line, or a vertex of two). When no bend satisfies them all (e.g. opposite
 * tendons both pulled: only backbone compression could serve that, which CC cannot represent),
 * the least-squares bend over the violated constraints is taken and the residual reported.
 * The calibrated tendon angle and radial offsets and the zero offsets are applied.
 */
#pragma once

#include "endo/core/robot_config.h"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host::mechanics {

/// Result of ccPoseFromDisplacements.
struct CcInverse {
  Pose pose{};            ///< theta1/theta2 per segment (theta2 >= 0; theta1 = 0 if straight)
  TendonValues slack_mm;  ///< path shortening minus effective pull: > 0 slack, 0 taut
  /// Largest pull the bend could not serve (tendon longer than its path), mm: 0 when the pulls
  /// are consistent with some constant-curvature shape.
  double residual_mm = 0;
};

/**
 * Constant-curvature configuration for commanded tendon displacements (mm, positive = pulled
 * in; the calibrated zero offset of each tendon is added).
 * @param desc           robot (geometry and corrections)
 * @param displacements_mm pull of every tendon, [segment][tendon]; must be finite
 */
CcInverse ccPoseFromDisplacements(const RobotDescription& desc,
                                  const TendonValues& displacements_mm);

}  // namespace endo::host::mechanics
