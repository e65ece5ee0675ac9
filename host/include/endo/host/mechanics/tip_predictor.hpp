/**
 * @file tip_predictor.hpp
 * @brief One entry point for "where does the tip go for this command", over every shape model
 *        (constant curvature, per-gap PCC, Cosserat), for calibration, evaluation and IK.
 *
 * A TipPredictor is stateful so that a sequence of commands given in order behaves like the
 * robot driven through it: the Cosserat solve is warm-started from the previous row, and the
 * sign of each tendon's last motion (the friction history) is carried from row to row, so the
 * same command reached from two sides can give two shapes. reset() forgets both.
 *
 * Every result is in the robot base frame (like forwardKinematics()); trackerPoint() maps a tip
 * frame into a measurement (tracker) frame with the robot file's [tracker] placement.
 */
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "endo/core/mapping.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cc_inverse.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host::mechanics {

/// The shape models (workspace.hpp): kConstantCurvature and kPiecewiseConstantCurvature
/// recover the configuration with ccPoseFromDisplacements(), then one arc per segment or per
/// gap; kCosserat solves the displacement-driven rod statics.
using endo::host::ShapeModel;

/// Options of a TipPredictor.
struct TipPredictorOptions {
  /// Loads, discretisation and tolerances of the Cosserat solve (gravity in the world frame;
  /// the robot file's gravity direction mounts the base, see CosseratModel::mounting).
  CosseratOptions cosserat;
  /// Fill TipPrediction::shape (every disc frame), not only the tip.
  bool record_shape = false;
};

/// One prediction.
struct TipPrediction {
  SolveStatus status = SolveStatus::kNotConverged;
  std::string message;            ///< why it failed, or a one-line summary
  Frame tip = Frame::Identity();  ///< tip frame (top face of the last disc), base frame
  SpineFrames shape;              ///< when record_shape (empty on failure)
  Pose pose{};                    ///< CC and PCC: the recovered configuration
  TendonValues tensions_N;        ///< Cosserat: solved tensions (0 for CC and PCC)
  TendonValues slack_mm;          ///< slack of every tendon (> 0: slack)
  /// CC and PCC: pull the bend could not serve (ccPoseFromDisplacements), mm; Cosserat: the
  /// solver's final residual.
  double residual = 0;
  int iterations = 0;  ///< Cosserat Newton iterations (0 otherwise)
  /// True when status == kOk; the other fields are meaningful only then.
  bool ok() const { return status == SolveStatus::kOk; }
};

/**
 * Predicts tip frames for commanded tendon displacements, row after row.
 */
class TipPredictor {
 public:
  /**
   * @param desc    robot (copied: a fitter builds one predictor per perturbed description)
   * @param model   shape model
   * @param options loads and solver settings
   */
  TipPredictor(RobotDescription desc, ShapeModel model, TipPredictorOptions options = {});

  /**
   * Tip for commanded displacements (mm, positive = pulled in by the servo, before the
   * calibrated zero offsets, which the model adds). Updates the friction history (the sign of
   * each tendon's change since the previous call) and, on success, the warm start.
   */
  TipPrediction predictFromDisplacements(const TendonValues& displacements_mm);

  /**
   * Tip for a configuration commanded through a mapping (what the firmware's `pose` does):
   * the mapping's pulls, then predictFromDisplacements. A mapping failure is kInvalidInput.
   */
  TipPrediction predictFromPose(const Pose& pose, Mapping mapping);

  /// Forgets the warm start and the friction history (the next row starts cold, at rest).
  void reset();

  /// Sign of each tendon's last motion: +1 pulled in, -1 let out, 0 not moved yet.
  const TendonValues& motionSign() const { return motion_sign_; }

  /// The description the predictor was built with.
  const RobotDescription& description() const { return desc_; }

  /// The shape model.
  ShapeModel model() const { return model_; }

 private:
  TipPrediction predictCc(const TendonValues& displacements_mm) const;
  TipPrediction predictCosserat(const TendonValues& displacements_mm);

  RobotDescription desc_;
  ShapeModel model_;
  TipPredictorOptions options_;
  CosseratModel cosserat_model_;  // built once: a fitter builds one predictor per perturbation
  CosseratOptions cosserat_;
  CosseratWarmStart warm_;
  TendonValues last_command_mm_;
  TendonValues motion_sign_;
  bool has_last_command_ = false;
};

/// Rotation of a rotation vector given in degrees (axis * angle); identity for the zero vector.
Eigen::Matrix3d rotationFromVector_deg(const Eigen::Vector3d& rotation_deg);

/**
 * Rotation tracker_R_base of the robot file's [tracker] placement (its rotation vector, deg).
 */
Eigen::Matrix3d trackerBaseRotation(const TrackerPlacement& tracker);

/**
 * The point a tracker measures for a tip frame: the marker offset (tip frame) carried by the
 * tip, then the base pose in the tracker frame: p = t_base + R_base (tip * marker_offset), mm.
 * @param desc    robot (its `tracker` placement)
 * @param tip     tip frame in the robot base frame (TipPrediction::tip)
 */
Eigen::Vector3d trackerPoint(const RobotDescription& desc, const Frame& tip);

/// The tip frame (with the marker offset as its origin) in the tracker frame.
Frame trackerFrame(const RobotDescription& desc, const Frame& tip);

}  // namespace endo::host::mechanics
