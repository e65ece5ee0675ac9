/**
 * @file workspace.hpp
 * @brief The paper's workspace exploration, reproduced in simulation.
 *
 * The paper (section "Evaluation") drives every segment "through all possible segment values
 * of theta1 and theta2 successively", 1728 motions, with "restrictions applied to prevent the
 * spine or end effector from colliding with the base (-Z positions)". Our reading: each
 * segment takes 12 states, 4 bending directions theta1 in {0, 90, 180, 270} deg (the four
 * cardinal tendons) times 3 bending angles theta2 in {1/3, 2/3, 1} x max_bend; the segments
 * are nested loops, base segment outermost (successive), so 12^3 = 1728 motions for ENDO.
 * A motion whose spine would dip below the base plane (any backbone point with z < 0) is
 * not commanded: it is counted as skipped, never drawn.
 */
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "endo/core/actuation.h"
#include "endo/core/mapping.h"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host {

/// Which model predicts the spine's shape for a commanded configuration.
enum class ShapeModel {
  kConstantCurvature,           ///< one arc per segment (kinematics.hpp): the commanded shape
  kPiecewiseConstantCurvature,  ///< one arc per disc gap, rigid discs (mechanics/pcc.hpp)
  kCosserat                     ///< Cosserat rod driven by the servos' tendon displacements
};

/// "cc", "pcc", "cosserat".
const char* shapeModelName(ShapeModel model);

/// Cosserat options for workspace sweeps (see ExplorationOptions::cosserat).
inline mechanics::CosseratOptions workspaceCosseratOptions() {
  mechanics::CosseratOptions options;
  options.moment_tolerance_Nmm = 1e-6;
  options.length_tolerance_mm = 1e-6;
  return options;
}

/// How to sample the configuration space.
struct ExplorationOptions {
  int directions = 4;  ///< theta1 values per segment, evenly spaced from 0 (paper: 4)
  int bends = 3;       ///< theta2 values per segment, k/bends x max_bend, k = 1..bends (paper: 3)
  Mapping mapping = Mapping::kPaper;  ///< turns each pose into servo commands
  ShapeModel model = ShapeModel::kConstantCurvature;
  /// Loads and tolerances for ShapeModel::kCosserat (gravity on by default). The workspace
  /// asks for 1e-6 N mm / 1e-6 mm residuals, far below anything measurable: the solver's
  /// 1e-8 default stalls on rounding for the paper mapping's inconsistent pulls.
  mechanics::CosseratOptions cosserat = workspaceCosseratOptions();
};

/// One commanded motion and what the model predicts for it.
struct WorkspaceSample {
  int index = 0;  ///< position in the exploration sequence
  Pose pose{};
  Eigen::Vector3d tip_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_axis = Eigen::Vector3d::UnitZ();  ///< tip's z-axis (pointing direction)
  double min_z_mm = 0;      ///< lowest backbone point (endo::lowestBackboneZ_mm, base_plane.h)
  bool below_base = false;  ///< endo::crossesBasePlane: the commanded spine crosses z = 0
  ServoTargets servos{};    ///< commands the mapping gives
  Eigen::Vector3d cc_tip_mm = Eigen::Vector3d::Zero();  ///< commanded (constant-curvature) tip
  bool solved = true;         ///< false when the Cosserat solve failed (the sample is not kept)
  std::string solve_message;  ///< the solver's message when it failed
  int iterations = 0;         ///< Cosserat Newton iterations
};

/// Summary numbers of a workspace.
struct WorkspaceStats {
  int composed = 0;  ///< motions composed by the protocol
  int reached = 0;   ///< motions kept (spine above the base plane)
  int skipped_below_base = 0;
  int clamped_motions = 0;               ///< kept motions in which a servo limit clamped a command
  int failed_solves = 0;                 ///< Cosserat solves that did not converge (not kept)
  std::string first_failure;             ///< the solver's message for the first of them
  double mean_deviation_from_cc_mm = 0;  ///< mean |tip - commanded CC tip|
  double max_deviation_from_cc_mm = 0;
  Eigen::Vector3d min_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_mm = Eigen::Vector3d::Zero();
  double max_reach_mm = 0;     ///< largest |tip|
  double min_reach_mm = 0;     ///< smallest |tip|
  double max_radial_mm = 0;    ///< largest distance from the Z axis
  double hull_volume_mm3 = 0;  ///< convex hull of the tips
  double spine_length_mm = 0;
};

/// Number of motions the protocol composes: (directions * bends)^segments.
long explorationSize(const RobotConfig& robot, const ExplorationOptions& options);

/// The i-th pose of the exploration sequence (nested loops, base segment outermost).
Pose explorationPose(const RobotConfig& robot, const ExplorationOptions& options, long index);

/**
 * Predicts one pose: servo commands by the mapping, base-plane check on the commanded
 * (constant-curvature) shape, and the tip by the chosen model. For the Cosserat model the
 * spine is driven by the tendon displacements the clamped servo angles really make.
 * @param warm warm start carried along a sequence of Cosserat solves (may be null)
 */
WorkspaceSample evaluatePose(const RobotDescription& robot, const Pose& pose,
                             const ExplorationOptions& options,
                             mechanics::CosseratWarmStart* warm = nullptr);

/// Progress callback: (done, total).
using Progress = std::function<void(long, long)>;

/**
 * Runs the whole exploration; keeps the motions above the base plane (and, for the Cosserat
 * model, whose solve converged; stats->failed_solves counts the others).
 */
std::vector<WorkspaceSample> exploreWorkspace(const RobotDescription& robot,
                                              const ExplorationOptions& options,
                                              WorkspaceStats* stats, const Progress& progress = {});

/// Summary statistics of kept samples (composed = motions composed, failed_solves = those lost
/// to non-converged Cosserat solves).
WorkspaceStats summarize(const RobotDescription& robot, const std::vector<WorkspaceSample>& kept,
                         long composed, int failed_solves = 0);

/// Copies the counts exploreWorkspace() gathered (skips, failures) into summarize()'s result.
WorkspaceStats summarize(const RobotDescription& robot, const std::vector<WorkspaceSample>& kept,
                         long composed, const WorkspaceStats& counted);

/// Writes the samples as CSV (header row; angles in degrees, positions in mm).
void writeWorkspaceCsv(const RobotConfig& robot, const std::vector<WorkspaceSample>& samples,
                       const std::string& path);

}  // namespace endo::host
