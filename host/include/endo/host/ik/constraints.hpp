/**
 * @file constraints.hpp
 * @brief What makes a commanded configuration acceptable: servo limits through the mapping,
 *        slack, the bending bounds and the base plane. Checked on every IK answer with the
 *        board's own arithmetic (the core's mapping and servo chain), and linearised for the
 *        solver.
 *
 * Rules (docs/ik.md):
 * - Servo limits: a servo that cannot pull its tendon as far as the mapping asks (clamped at
 *   the pulling end of its range) does not make the commanded shape: infeasible. A tendon the
 *   mapping asks to pay out past the servo's lower limit (the constant-curvature mapping's
 *   far-side tendons on a robot zeroed taut at the limit) is held at the limit: allowed, and
 *   counted as `held` in the report.
 * - Slack: a tendon pulled less than the constant-curvature path of its segment shortens it
 *   (by more than slack_tolerance_mm) is loose and cannot hold the shape: infeasible.
 * - Base plane: the commanded backbone must stay above z = 0 (lowestBackboneZ_mm, the rule
 *   of the paper's exploration).
 * - Bending: theta2 in [0, max_bend_rad] per segment (enforced by the solver's chart).
 */
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "endo/core/actuation.h"
#include "endo/core/mapping.h"
#include "endo/core/robot_config.h"

namespace endo::host::ik {

/// Which constraints apply and how a command is mapped to servos.
struct ConstraintOptions {
  Mapping mapping = Mapping::kPaper;  ///< turns a configuration into tendon pulls
  bool servo_limits = true;           ///< servos must reach every pull they are asked for
  bool slack = true;                  ///< pulled tendons must not be loose
  bool base_plane = true;             ///< backbone above z = 0
  int backbone_samples = 16;          ///< points per segment checked against the base plane
  double slack_tolerance_mm = 0.05;   ///< looseness below this is rounding
};

/// The verdict on one command, with the servo commands it makes.
struct ConstraintReport {
  bool feasible = true;
  std::string violation;           ///< first violated rule, in words (empty when feasible)
  TendonPulls pulls{};             ///< what the mapping asks of every tendon
  ServoTargets servos{};           ///< clamped servo commands and ticks (the board's numbers)
  int over_limit = 0;              ///< servos that cannot pull as far as asked
  int held = 0;                    ///< tendons asked to pay out past the lower limit, held there
  int slack = 0;                   ///< pulled tendons looser than their path needs
  double min_z_mm = 0;             ///< lowest commanded backbone point
  double max_bend_excess_rad = 0;  ///< largest theta2 beyond max_bend_rad (0: within)
};

/// Checks a configuration against every rule with the board's integer mapping and servo chain.
ConstraintReport checkCommand(const RobotConfig& robot, const Pose& pose,
                              const ConstraintOptions& options);

/// Pull (mm) servo `servo` makes at its angle limit on the pulling side.
double pullingLimit_mm(const ServoConfig& servo);

/**
 * The constraints as inequalities g(x) >= 0 on the bending vectors x (tip_model.hpp), for
 * the solver: per tendon, pulling limit minus the mapping's pull; per backbone sample point,
 * its height. Only those below an activation level are returned, with gradients (analytic for
 * the constant-curvature mapping, central differences for the paper's).
 */
class BendingConstraints {
 public:
  BendingConstraints(const RobotConfig& robot, const ConstraintOptions& options);
  /**
   * Constraints with g(x) < activation: values and gradient rows.
   * @param x          bending vectors
   * @param activation level below which a constraint is returned (mm)
   * @param values     out, g of each returned constraint (mm)
   * @param gradients  out, one row per returned constraint (mm per rad)
   */
  void active(const Eigen::VectorXd& x, double activation, std::vector<double>& values,
              std::vector<Eigen::VectorXd>& gradients) const;

  /**
   * The mapping's pull of every tendon (flattened segment by segment, mm) and its Jacobian
   * with respect to x (analytic for the constant-curvature mapping, central differences of
   * the board's mapping for the paper's).
   */
  void pulls(const Eigen::VectorXd& x, Eigen::VectorXd& pull_mm, Eigen::MatrixXd& jacobian) const;

  /// Pull range each tendon's servo reaches, [lower, upper] mm (flattened).
  void pullRange(Eigen::VectorXd& lower_mm, Eigen::VectorXd& upper_mm) const;

 private:
  void servoValues(const Eigen::VectorXd& x, Eigen::VectorXd& g) const;
  double pointZ(const Eigen::VectorXd& x, int segment, double fraction) const;
  RobotConfig robot_;
  ConstraintOptions options_;
  Eigen::VectorXd limit_mm_;  // pulling limit per tendon (flattened)
  Eigen::MatrixXd cc_pull_;   // cc mapping: pull = cc_pull_ * x
};

}  // namespace endo::host::ik
