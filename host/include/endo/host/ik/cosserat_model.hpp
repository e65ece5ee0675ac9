/**
 * @file cosserat_model.hpp
 * @brief Cosserat-predicted IK: the command whose Cosserat tip (gravity, tip load, a
 *        calibrated robot file) is the target, so that sag and compression are compensated.
 *
 * Two command spaces:
 * - the configuration through a mapping (what the firmware's `pose` takes): the variables are
 *   the bending vectors, the rod is driven by the tendon displacements the mapping's servo
 *   commands make (clamped at the servo limits, as on the board);
 * - per-tendon displacements directly (one synchronised move of every tendon servo): the
 *   variables are the pulls in mm, bounded by each servo's reachable range.
 *
 * The Jacobian is exact: every rod solve also returns d tip / d pulls (dual numbers through
 * the shooting integration and the implicit function theorem on the converged rod problem,
 * mechanics/cosserat.hpp), the Jacobian of the active set where tendons are slack; the
 * configuration space multiplies it by the mapping's d pulls / d configuration. Cold solves
 * start from the constant-curvature IK answer for the same target.
 */
#pragma once

#include <memory>

#include "endo/host/ik/solver.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host::ik {

/// Which command a Cosserat IK solves for.
enum class CosseratCommand {
  kConfiguration,  ///< theta1/theta2 per segment through a mapping
  kDisplacements   ///< every tendon's pull directly
};

/// Options of the rod solves inside the IK (tolerances of the workspace sweep by default).
mechanics::CosseratOptions ikCosseratOptions();

/**
 * The rod model in the bending chart: configuration -> mapping -> clamped servo pulls -> rod.
 * @param robot    robot file (geometry, physics, calibration)
 * @param mapping  paper or constant-curvature mapping
 * @param options  loads and tolerances of the rod solves
 */
std::unique_ptr<TipModel> makeCosseratConfigurationModel(const RobotDescription& robot,
                                                         Mapping mapping,
                                                         const mechanics::CosseratOptions& options);

/// The rod model over tendon displacements (mm, segment by segment), box-bounded by servos.
std::unique_ptr<TipModel> makeCosseratDisplacementModel(const RobotDescription& robot,
                                                        const mechanics::CosseratOptions& options);

/**
 * A Cosserat IK solver in either command space. Its verification runs the rod once more on
 * the command as the board makes it (rounded servo pulses) with samples recorded, and rejects
 * a command whose predicted backbone dips below the base plane or (configuration space) that
 * checkCommand() rejects; in the displacement space a servo limit is a bound, never passed.
 * @param options IK options (at most 6 starts, at least 100 iterations a start; the rounded
 *        command must land within command_tolerance_mm: about 0.02 mm of tip per micrometre
 *        of pull on the default ENDO)
 */
IkSolver makeCosseratSolver(const RobotDescription& robot, CosseratCommand command,
                            const mechanics::CosseratOptions& cosserat, IkOptions options);

/// Flattened tendon values (segment by segment) <-> the core's pulls.
Eigen::VectorXd flattenPulls(const RobotConfig& robot, const TendonPulls& pulls);
/// Inverse of flattenPulls.
TendonPulls unflattenPulls(const RobotConfig& robot, const Eigen::VectorXd& x);

}  // namespace endo::host::ik
