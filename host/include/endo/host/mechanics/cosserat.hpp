/**
 * @file cosserat.hpp
 * @brief Cosserat-rod statics of the tendon-driven spine (Rucker & Webster 2011 style), with
 *        gravity, disc masses and tip loads, driven by tendon tensions or tendon displacements.
 *
 * Model (full derivation and validation in docs/mechanics.md):
 * - The spine of every segment is a stack of `disc_count` cells: a flexible gap of length gap_mm
 *   (the ligaments, a Cosserat rod with K_se = diag(GA, GA, EA), K_bt = diag(EI, EI, GJ) from
 *   SegmentPhysics::backbone) followed by a rigid disc of height disc_height_mm. The rest shape
 *   is straight (v* = e3, u* = 0). The first gap sits on the base plate (s = 0).
 * - Tendons are routed straight along the spine: in the body frame the tendon of angle beta and
 *   offset r sits at r_i = r (cos beta, sin beta, 0), constant, so its path is p + R r_i
 *   (Rucker-Webster with r_i' = r_i'' = 0). Tendon k of segment i runs from the base plate to
 *   the top face of segment i's last disc, through every proximal segment. Tendons are
 *   frictionless and inextensible.
 * - Equilibrium is written for the composite cross-section (rod + the tendons crossing it):
 *   N' = -f, M' = -p' x N (Kirchhoff), where N = n + sum tau_i t_i and
 *   M = m + sum (R r_i) x tau_i t_i. This is algebraically the same as Rucker-Webster's
 *   distributed tendon loads plus their point force/moment at each termination (the
 *   termination jump appears as a change of the tendon set in the constitutive split).
 *   External loads are disc weights (point loads at disc centres) and the tip force/moment.
 * - In the gaps the state is (p, R, v, u) with Rucker-Webster's strain ODE
 *   J(v, u) [v'; u'] = [-u x n_b; -u x m_b - v x n_b], integrated with fixed-step RK4.
 * - Base clamped at the origin of the base frame with identity orientation; the base frame's
 *   orientation in the world is CosseratOptions::base_rotation. Loads are given in the world
 *   frame; every output (frames, samples, reactions) is in the robot base frame, the same frame
 *   forwardKinematics() uses.
 *
 * Units: mm, N, N mm, N mm^2, grams for masses, m/s^2 for gravity, radians.
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "endo/core/robot_config.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cosserat_model.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host::mechanics {

/// One number per tendon, indexed [segment][tendon] like the core's TendonPulls.
struct TendonValues {
  double value[kMaxSegments][kMaxTendons] = {};
  /// Value of tendon `tendon` of segment `segment`.
  double& operator()(int segment, int tendon) { return value[segment][tendon]; }
  /// Value of tendon `tendon` of segment `segment`.
  double operator()(int segment, int tendon) const { return value[segment][tendon]; }
};

/// Converts the core's float pulls (mm) into TendonValues.
TendonValues fromPulls(const TendonPulls& pulls);

/// Loads, discretisation and tolerances of a Cosserat solve.
struct CosseratOptions {
  /// Gravity in the world frame, m/s^2. Zero turns gravity off.
  Eigen::Vector3d gravity_mps2{0.0, 0.0, -9.81};
  /// Orientation of the robot base frame in the world (world_R_base). Identity: spine pointing
  /// up along world +Z.
  Eigen::Matrix3d base_rotation = Eigen::Matrix3d::Identity();
  /// Point force at the tip (top face of the last disc), world frame, N.
  Eigen::Vector3d tip_force_N = Eigen::Vector3d::Zero();
  /// Point moment at the tip, world frame, N mm.
  Eigen::Vector3d tip_moment_Nmm = Eigen::Vector3d::Zero();
  /// RK4 steps across each gap (the flexible part). Measured over the 1728-pose workspace of the
  /// default ENDO: 2 steps put the tip within 2.3e-4 mm of a 16-step solution, 1 step 3.7e-3 mm.
  int steps_per_gap = 2;
  /// Newton iterations allowed before the solve reports kNotConverged.
  int max_iterations = 60;
  /// Convergence: |tip moment residual| below this, N mm.
  double moment_tolerance_Nmm = 1e-8;
  /// Convergence (displacement drive): complementarity residual below this, mm.
  double length_tolerance_mm = 1e-8;
  /// Fill CosseratResult::samples and ::frames (off for fast workspace sweeps that only need
  /// the tip: the tip frame is always filled on success).
  bool record_samples = true;
  /// Fill CosseratResult::tip_jacobian: the derivative of the tip with respect to the command
  /// (displacements or tensions), exact, by the implicit function theorem on the converged
  /// shooting problem. Costs one or two dual-number integrations (about 6 plain ones).
  bool tip_jacobian = false;
  /// With tip_jacobian: give a slack tendon the column it has once its slack is taken up (the
  /// one-sided derivative of pulling it in from the same shape) instead of zero. Pulling a
  /// slack tendon changes nothing until it is taut, so the active-set Jacobian is blind to it;
  /// IK uses this one to see which slack tendons to take up.
  bool tip_jacobian_slack_as_taut = false;
  /// Sign of each tendon's last motion (+1 pulled in, -1 let out, 0 unknown), for the
  /// direction-dependent friction of [segment.model] friction_coefficient. TipPredictor
  /// carries it from row to row; 0 everywhere (the default) means no friction direction.
  TendonValues tendon_motion_sign;
};

/// Outcome of a solve. Anything but kOk means the result holds no shape.
enum class SolveStatus {
  kOk = 0,
  kInvalidInput,       ///< description or options unusable (message says which field)
  kNotConverged,       ///< Newton ran out of iterations or could not decrease the residual
  kIntegrationFailed,  ///< the rod equations broke down at the initial guess (e.g. a tendon
                       ///< path of zero length, or a compressed-through backbone)
};

/// Short name of a status ("ok", "invalid-input", "not-converged", "integration-failed").
const char* solveStatusName(SolveStatus status);

/// The backbone at one arc length.
struct BackboneSample {
  double s_mm = 0;                   ///< reference arc length from the base plate
  int segment = 0;                   ///< segment the sample belongs to
  bool disc_top = false;             ///< sample at a disc's top face (strains there: none)
  Eigen::Vector3d position_mm;       ///< p(s), base frame
  Eigen::Matrix3d rotation;          ///< R(s), base frame
  Eigen::Vector3d force_N;           ///< rod internal force n(s) (without tendons), base frame
  Eigen::Vector3d moment_Nmm;        ///< rod internal moment m(s) (without tendons), base frame
  Eigen::Vector3d curvature_per_mm;  ///< u(s) body frame (zero inside rigid discs)
};

/**
 * Warm-start state carried from one solve to the next (e.g. along a trajectory or workspace
 * sweep). Pass the same object to consecutive solves of the same robot; it is updated only by
 * successful solves, so a failure never poisons the next start.
 */
struct CosseratWarmStart {
  bool valid = false;         ///< false: the next solve starts cold
  bool displacement = false;  ///< true if saved by solveDisplacements (has tension columns)
  int tendon_count = 0;       ///< total tendons of the robot it was saved for
  Eigen::VectorXd unknowns;   ///< base moment (3, N mm) then tensions (N)
  Eigen::MatrixXd jacobian;   ///< last Jacobian of the shooting map, reused (Broyden)
};

/// Result of a Cosserat solve.
struct CosseratResult {
  SolveStatus status = SolveStatus::kNotConverged;
  std::string message;   ///< why it failed, or a one-line summary on success
  int iterations = 0;    ///< Newton iterations
  int integrations = 0;  ///< shooting integrations (base to tip), including Jacobian columns
  int jacobians = 0;     ///< exact (dual-number) Jacobians of the shooting map (0 when fully warm)
  double residual = 0;   ///< final max(|tip moment residual| N mm, |complementarity| mm)
  TendonValues tensions_N;        ///< tendon tensions (input or solved), >= 0 when solved
  TendonValues length_change_mm;  ///< rest path length minus path length (positive = shorter)
  TendonValues slack_mm;          ///< displacement drive: commanded minus actual path length
  Eigen::Vector3d base_force_N = Eigen::Vector3d::Zero();     ///< base reaction on the spine
  Eigen::Vector3d base_moment_Nmm = Eigen::Vector3d::Zero();  ///< base reaction moment
  /// Smallest axial distance between the rims (disc_diameter_mm) of neighbouring discs, over
  /// every gap; negative: the rims would overlap. Disc contact is not modelled, so such a
  /// result is outside the model's validity (the message then carries a warning).
  double min_disc_clearance_mm = 0;
  std::vector<BackboneSample> samples;  ///< base to tip, when record_samples (empty on failure)
  SpineFrames frames;  ///< disc top faces, segment ends and tip (discs empty unless recorded)
  /**
   * With CosseratOptions::tip_jacobian: d(tip position mm, tip z axis) / d(command), 6 rows
   * (position, then axis) and one column per tendon, segment by segment (the order of
   * CosseratModel::tendons). Command: displacement in mm (displacement drive) or tension in N
   * (tension drive). Displacement drive: the Jacobian of the active set at the solution, a
   * slack tendon's column is zero (letting it out or pulling it a little changes nothing);
   * a tendon exactly at the boundary (no tension, no slack) counts as taut, so its column is
   * the one-sided derivative of pulling it in. Empty otherwise.
   */
  Eigen::Matrix<double, 6, Eigen::Dynamic> tip_jacobian;
  /// True when status == kOk; the shape fields are meaningful only then.
  bool ok() const { return status == SolveStatus::kOk; }
};

/**
 * Static shape for given tendon tensions (N, negative values rejected).
 * Shooting on the base moment (3 unknowns; the base force is the sum of the external loads),
 * Newton with the exact Jacobian (forward-mode dual numbers through the integration),
 * Broyden updates when warm.
 * @param desc     robot (segments, tendons, physics)
 * @param tensions_N tension of every tendon, [segment][tendon]
 * @param options  loads, steps and tolerances
 * @param warm     optional in/out warm start (updated only on success)
 */
[[nodiscard]] CosseratResult solveTensions(const RobotDescription& desc,
                                           const TendonValues& tensions_N,
                                           const CosseratOptions& options,
                                           CosseratWarmStart* warm = nullptr);

/**
 * Static shape for given tendon displacements (mm, positive = pulled in by the servo), with
 * tendons free to go slack: for every tendon tau >= 0, slack = (rest - displacement) - path
 * >= 0 and tau * slack = 0, solved as Fischer-Burmeister equations together with the tip
 * moment residual by a semismooth Newton method with backtracking line search.
 * @param desc            robot
 * @param displacements_mm pull of every tendon, [segment][tendon]
 * @param options         loads, steps and tolerances
 * @param warm            optional in/out warm start (updated only on success)
 */
[[nodiscard]] CosseratResult solveDisplacements(const RobotDescription& desc,
                                                const TendonValues& displacements_mm,
                                                const CosseratOptions& options,
                                                CosseratWarmStart* warm = nullptr);

/**
 * Tension drive on a model built (and possibly perturbed) by the caller: the same solve as the
 * description overload, which is buildCosseratModel() followed by this. Tensions are those at
 * the base plate (the servo side of any friction).
 */
[[nodiscard]] CosseratResult solveTensions(const CosseratModel& model,
                                           const TendonValues& tensions_N,
                                           const CosseratOptions& options,
                                           CosseratWarmStart* warm = nullptr);

/**
 * Displacement drive on a model built (and possibly perturbed) by the caller. Each tendon's
 * effective pull is the commanded displacement plus its zero offset and pretension pull; its
 * own stretch (stretch_mm_per_N times its tension) lengthens it.
 */
[[nodiscard]] CosseratResult solveDisplacements(const CosseratModel& model,
                                                const TendonValues& displacements_mm,
                                                const CosseratOptions& options,
                                                CosseratWarmStart* warm = nullptr);

/// Same as above with the core's TendonPulls (e.g. from endo::ccTendonPulls).
[[nodiscard]] CosseratResult solveDisplacements(const RobotDescription& desc,
                                                const TendonPulls& displacements_mm,
                                                const CosseratOptions& options,
                                                CosseratWarmStart* warm = nullptr);

}  // namespace endo::host::mechanics
