/**
 * @file tip_model.hpp
 * @brief Forward models for inverse kinematics: the tip (position and pointing direction) and
 *        its Jacobian with respect to the solver's variables.
 *
 * The configuration (theta1, theta2) of a segment is a polar chart that is singular at
 * theta2 = 0 (theta1 is then undefined and d tip / d theta1 vanishes). The solver therefore
 * works on the bending vector b = theta2 (cos theta1, sin theta1) of every segment, which is
 * smooth everywhere, including the straight pose; poseFromBending() converts back.
 * In that chart a constant-curvature segment of length L is the rigid motion
 *   p = L (bx f, by f, g),  R = I + g W + f W^2,  W = [w]x,  w = (-by, bx, 0),
 * with g = sin(theta2)/theta2 and f = (1 - cos theta2)/theta2^2 (Rodrigues' formula for the
 * rotation by theta2 about the axis Rz(theta1) e_y, the arc of kinematics.hpp), so the
 * Jacobian is analytic.
 */
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "endo/core/robot_config.h"

namespace endo::host::ik {

/// The tip as a model predicts it.
struct TipState {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< tip's z axis (unit pointing direction)
};

/// Rows of a tip Jacobian: 0-2 position (mm per unit of x), 3-5 axis (per unit of x).
using TipJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// How a model's variables are bounded.
enum class VariableBounds {
  kBendingDisc,  ///< pairs (bx, by) per segment with |b| <= max_bend_rad (theta2 in [0, max])
  kBox           ///< each variable within [lower, upper]
};

/**
 * A forward model the IK solver can drive. Implementations: constant curvature and
 * piecewise constant curvature (analytic Jacobians, this file), Cosserat (cosserat_model.hpp,
 * exact Jacobians from the rod solve).
 */
class TipModel {
 public:
  virtual ~TipModel() = default;
  /// Number of variables (2 x segments in the bending chart, tendons for displacements).
  virtual int variableCount() const = 0;
  /// How the variables are bounded; lower()/upper() hold the box or (per pair) the radius.
  virtual VariableBounds bounds() const = 0;
  /// Lower bounds (kBox) or, per variable pair, 0 (kBendingDisc).
  virtual Eigen::VectorXd lower() const = 0;
  /// Upper bounds (kBox) or, per variable of a pair, the segment's max_bend_rad.
  virtual Eigen::VectorXd upper() const = 0;
  /**
   * Evaluates the tip at x and, when jacobian is not null, its Jacobian (6 x variableCount).
   * @return false when the model has no answer at x (e.g. a Cosserat solve that failed);
   *         message() then says why
   */
  virtual bool evaluate(const Eigen::VectorXd& x, TipState& tip, TipJacobian* jacobian) = 0;
  /// Models with approximate Jacobians (Broyden): forget the approximation, recompute next.
  virtual void refreshJacobian() {}
  /**
   * Moves x, the point evaluated last, to an equivalent one (same tip) where the Jacobian
   * sees more: the tendon-displacement model takes up the slack of slack tendons, so that
   * pulling them acts at once (their one-sided column) and letting them out is free. The
   * default changes nothing.
   */
  virtual void equivalent(Eigen::VectorXd& x) { (void)x; }
  /// Why the last evaluate() failed.
  virtual std::string message() const { return {}; }
  /// Short name for reports ("cc", "pcc", "cosserat").
  virtual std::string name() const = 0;
};

/// Bending vectors (bx, by per segment) of a pose: x[2i] = theta2 cos theta1, x[2i+1] = ... sin.
Eigen::VectorXd bendingFromPose(const RobotConfig& robot, const Pose& pose);

/**
 * The pose of bending vectors: theta2 = |b| (>= 0), theta1 = atan2(by, bx) in [0, 2 pi).
 * A straight segment (|b| below 1e-12 rad) keeps theta1 from `previous` when given, else 0, so
 * that a path through the singular pose does not swing theta1 around.
 */
Pose poseFromBending(const RobotConfig& robot, const Eigen::VectorXd& x,
                     const Pose* previous = nullptr);

/// Constant curvature per segment (kinematics.hpp), analytic Jacobian.
std::unique_ptr<TipModel> makeConstantCurvatureModel(const RobotConfig& robot);

/// One arc per disc gap with rigid discs (mechanics/pcc.hpp), analytic Jacobian.
std::unique_ptr<TipModel> makePiecewiseConstantCurvatureModel(const RobotConfig& robot);

/**
 * The tip frame of a pose under one of the two kinematic models and its Jacobian in the
 * bending chart, for callers that want the Jacobian without a solver.
 * @param pcc       false: constant curvature; true: piecewise constant curvature
 * @param jacobian  out, 6 x 2 segments (position rows then axis rows), may be null
 */
TipState kinematicTip(const RobotConfig& robot, const Pose& pose, bool pcc, TipJacobian* jacobian);

}  // namespace endo::host::ik
