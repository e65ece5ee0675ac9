/**
 * @file solver.hpp
 * @brief Inverse kinematics over any TipModel: damped least squares (Levenberg-Marquardt)
 *        with bounds and inequality constraints, a secondary goal in the null space,
 *        warm starts along paths, multi-start for cold solves, and a minimum-distance answer
 *        for unreachable targets. docs/ik.md describes the method and its figures.
 *
 * Position targets fix 3 of the 2 x segments variables; the rest (3 on ENDO) go to the
 * secondary goal. Direction targets add the tip's pointing direction (2 more equations: the
 * axis' components across the target direction, weighted by direction_weight_mm).
 *
 * A solve ends in one of three ways, never silently:
 * - kOk: the model's tip is within the tolerances and the command passes checkCommand() with
 *   the board's arithmetic (servo limits, slack, base plane, bending bounds);
 * - kUnreachable: no start reached the target; `nearest_mm` is the closest feasible tip found
 *   (the minimum-distance problem: the same iteration from every start, among them the
 *   nearest of 4096 sampled feasible configurations) and `nearest_distance_mm` its distance;
 * - kFailed: the solver could not decide (no start converged nor became stationary, or the
 *   model failed); `message` says why. Neither of the last two is an answer.
 */
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "endo/host/ik/constraints.hpp"
#include "endo/host/ik/tip_model.hpp"

namespace endo::host::ik {

/// What the redundant variables are used for when the target leaves freedom.
enum class SecondaryGoal {
  kClosest,       ///< closest to the reference (the warm start or --from pose), in the chart
  kLeastBending,  ///< smallest sum of squared bending (or, for displacements, tendon pulls)
  kMidRange       ///< servos as far from their limits as possible (pulls near mid-range)
};

/// "closest", "least-bending", "mid-range".
const char* goalName(SecondaryGoal goal);
/// Parses goalName(); throws std::invalid_argument naming the choices.
SecondaryGoal parseGoal(const std::string& name);

/// A target for the tip.
struct IkTarget {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  /// Optional pointing direction of the tip's z axis (normalised by the solver).
  std::optional<Eigen::Vector3d> direction;
};

/// Tolerances, goal and effort.
struct IkOptions {
  SecondaryGoal goal = SecondaryGoal::kClosest;
  double position_tolerance_mm = 1e-3;  ///< |tip - target| the iteration converges to
  /// |tip - target| of the command as the board makes it (rounded angles and servo pulses)
  /// for success: the servos' resolution limits what any command can do (docs/ik.md).
  double command_tolerance_mm = 0.05;
  double direction_tolerance_rad = 1e-3;  ///< angle between tip axis and target direction
  double direction_weight_mm = 50;        ///< mm of position error worth 1 rad of direction
  int max_iterations = 60;                ///< per start
  int goal_iterations = 8;                ///< extra iterations for the goal once on target
  int max_starts = 16;                    ///< cold solves: starts tried before giving up
  unsigned seed = 12345;                  ///< random starts are reproducible
  double constraint_margin_mm = 0.02;     ///< constraints are kept this far inside
  double activation_mm = 1.0;             ///< constraints closer than this are watched
  ConstraintOptions constraints;          ///< mapping and rules (bending chart)
};

/// Outcome class of a solve.
enum class IkStatus { kOk, kUnreachable, kFailed };

/// "ok", "unreachable", "failed".
const char* ikStatusName(IkStatus status);

/// Result of a solve. The configuration and command are meaningful only when ok().
struct IkResult {
  IkStatus status = IkStatus::kFailed;
  std::string message;
  Eigen::VectorXd x;  ///< solver variables (bending vectors, or displacements in mm)
  Pose pose{};        ///< configuration (bending chart only)
  TipState tip;       ///< model's tip for the answer (as rounded for the board)
  double position_error_mm = 0;
  double direction_error_rad = 0;  ///< 0 without a direction target
  double goal_value = 0;           ///< secondary objective at the answer
  ConstraintReport report;         ///< the command checked with the board's arithmetic
  TipJacobian jacobian;            ///< d tip / d x at the answer (6 x variables)
  Eigen::Vector3d nearest_mm = Eigen::Vector3d::Zero();  ///< unreachable: closest tip found
  double nearest_distance_mm = 0;                        ///< unreachable: its distance
  int iterations = 0;                                    ///< over all starts
  int starts = 0;       ///< starts tried (1 for a warm solve that succeeded)
  int evaluations = 0;  ///< model evaluations
  bool warm = false;    ///< solved from the warm start without restarting
  bool ok() const { return status == IkStatus::kOk; }
};

/// Hooks a command space gives the solver (bending chart or tendon displacements).
struct CommandSpace {
  /// Inequalities g(x) >= 0 below the activation level, with gradients (may be empty).
  std::function<void(const Eigen::VectorXd&, double, std::vector<double>&,
                     std::vector<Eigen::VectorXd>&)>
      constraints;
  /// Gradient of the secondary goal at x given the reference (closest goal), and its value.
  std::function<double(const Eigen::VectorXd& x, const Eigen::VectorXd& reference,
                       Eigen::VectorXd& gradient)>
      goal;
  /// Final verdict on an answer: fills the result's pose/report, false with a reason if bad.
  std::function<bool(const Eigen::VectorXd& x, IkResult& result)> verify;
  /// The i-th start of a cold solve for a target (i >= 0).
  std::function<Eigen::VectorXd(int i, const IkTarget& target)> start;
};

/**
 * A solver bound to one model and command space; it keeps the last answer as the warm start
 * (and reference of the closest goal) for the next solve, so a path reuses it point to point.
 */
class IkSolver {
 public:
  /// A solver in a space; use makeBendingSolver() for the usual configuration space.
  IkSolver(std::unique_ptr<TipModel> model, CommandSpace space, const IkOptions& options);

  /**
   * Solves for a target. Warm from the last answer when there is one (falls back to a cold
   * multi-start if the warm start fails), else cold.
   */
  IkResult solve(const IkTarget& target);

  /// Solves warm from x0 (also the closest goal's reference), multi-start on failure.
  IkResult solveFrom(const IkTarget& target, const Eigen::VectorXd& x0);

  /// Forgets the warm start: the next solve is cold.
  void reset() { warm_valid_ = false; }

  /// Sets the warm start and reference without solving (e.g. the robot's current pose).
  void setWarmStart(const Eigen::VectorXd& x0);

  /// The model (e.g. to evaluate the tip or Jacobian of other configurations).
  TipModel& model() { return *model_; }
  /// Options in use.
  const IkOptions& options() const { return options_; }
  /// The command space's hooks (to build a variant of this solver).
  const CommandSpace& space() const { return space_; }
  /// Hands the model over (the solver is unusable afterwards).
  std::unique_ptr<TipModel> releaseModel() { return std::move(model_); }

 private:
  struct Local;
  Local localSolve(const IkTarget& target, const Eigen::VectorXd& x0,
                   const Eigen::VectorXd& reference);
  IkResult finish(const IkTarget& target, const Local& local, IkResult result);
  void project(Eigen::VectorXd& x) const;
  std::unique_ptr<TipModel> model_;
  CommandSpace space_;
  IkOptions options_;
  Eigen::VectorXd lower_, upper_;
  bool warm_valid_ = false;
  Eigen::VectorXd warm_;
  bool trace_ = false;  // ENDO_IK_TRACE set: one line per iteration on stderr
};

/**
 * The usual solver: bending vectors of every segment as variables, commands through a mapping
 * (options.constraints.mapping) checked with checkCommand(), base plane on the commanded
 * constant-curvature backbone.
 * @param robot  the robot (copied)
 * @param model  cc, pcc or a Cosserat model in the bending chart
 */
IkSolver makeBendingSolver(const RobotConfig& robot, std::unique_ptr<TipModel> model,
                           const IkOptions& options);

/// Error between a tip and a target: distance (mm) and, with a direction, angle (rad).
void tipError(const TipState& tip, const IkTarget& target, double& position_mm, double& angle_rad);

}  // namespace endo::host::ik
