/**
 * @file prediction.hpp
 * @brief The one place where calibration asks a model where the tip of a dataset's rows is.
 *
 * A row's command (pose, servo angles or tendon displacements) is first turned into the tendon
 * displacements the servos really make (commandDisplacements: the robot's mapping and servo
 * clamps for poses, the pulleys for servo angles), once per dataset: those do not depend on
 * anything a calibration fits. The models then predict the tip from the displacements with the
 * description's corrections applied, row after row in order (stateful: warm starts), and the
 * tracker placement maps the tip to the measured point in the tracker's frame
 * (mechanics::trackerPoint of tip_predictor.hpp).
 *
 * Models (ShapeModel of workspace.hpp, the same three the rest of the toolkit names):
 * - kConstantCurvature: constant curvature from tendon displacements. Per segment the bend
 *   vector theta2 (cos theta1, sin theta1) and an axial shortening are the minimum of the
 *   spine's elastic energy (EI, EA of the backbone with the correction scales) subject to every
 *   tendon being at most as long as the servo lets it (taut tendons carry tension, others go
 *   slack): a small convex QP solved in its dual (the tensions). This inverts the exact CC
 *   mapping where the pulls are consistent, and handles slack and the paper mapping's pulls
 *   that compress the spine. Zero offsets, compliance, angle and radial offsets apply.
 * - kPiecewiseConstantCurvature: the same bends, drawn with rigid discs (mechanics/pcc.hpp).
 * - kCosserat: mechanics::TipPredictor (tip_predictor.hpp), which applies the corrections,
 *   gravity along the robot's direction and the friction history, warm-started along the rows.
 */
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "endo/host/calibration/dataset.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host::calibration {

/**
 * Tendon displacements (mm, positive = pulled in) a row commands, before any correction: for
 * poses through the robot's default mapping and the servo limits (what the board does), for
 * servo angles through the pulleys (read-back angles when the dataset has them).
 */
mechanics::TendonValues commandDisplacements(const RobotDescription& robot, const Dataset& data,
                                             const Sample& row);

/// commandDisplacements() of every row.
std::vector<mechanics::TendonValues> commandDisplacements(const RobotDescription& robot,
                                                          const Dataset& data);

/// A predicted row.
struct TipPrediction {
  bool ok = false;
  std::string message;                                 ///< why it failed
  Eigen::Vector3d point_mm = Eigen::Vector3d::Zero();  ///< measured point, tracker frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     ///< tip axis, tracker frame
};

/// Settings of a prediction run.
struct PredictOptions {
  bool gravity = true;  ///< Cosserat: gravity along RobotDescription::gravity_direction
  /// Cosserat tolerances (the workspace's: 1e-6 N mm and mm).
  mechanics::CosseratOptions cosserat = [] {
    mechanics::CosseratOptions o;
    o.moment_tolerance_Nmm = 1e-6;
    o.length_tolerance_mm = 1e-6;
    o.record_samples = false;
    return o;
  }();
};

/// Progress: (rows done, rows in total).
using RowProgress = std::function<void(size_t, size_t)>;

/**
 * Predicts every row, in order (warm starts carried from row to row; a failed row restarts
 * the next one cold and is reported, never dropped).
 * @param robot         description with its corrections and tracker placement
 * @param displacements commandDisplacements() of the rows, in order
 */
std::vector<TipPrediction> predictTips(const RobotDescription& robot, ShapeModel model,
                                       const std::vector<mechanics::TendonValues>& displacements,
                                       const PredictOptions& options = {},
                                       const RowProgress& progress = {});

/// Rotation of a rotation vector given in degrees (axis * angle): the mechanics' own, the one
/// conversion the tracker placement and the fit share.
using mechanics::rotationFromVector_deg;

/// Rotation vector (deg) of a rotation matrix (inverse of rotationFromVector_deg).
Eigen::Vector3d rotationVector_deg(const Eigen::Matrix3d& rotation);

}  // namespace endo::host::calibration
