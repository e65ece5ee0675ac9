/**
 * @file evaluation.hpp
 * @brief Scoring a model against measured tips: RMSE raw, after removing the mean offset, and
 *        after a rigid registration fitted on the training rows (docs/calibration.md).
 *
 * - raw: |measured - predicted| as they are.
 * - offset: the set's own mean error vector removed first (the "mean-offset aligned" error:
 *   what is left once a constant tracker/base translation is taken out).
 * - rigid: predictions mapped by the rotation and translation (Kabsch / Umeyama without scale)
 *   that best fits the TRAINING rows, applied to every set: held-out rows never inform it.
 * Failed predictions are counted per set and excluded from the errors, never silently.
 */
#pragma once

#include <Eigen/Core>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/prediction.hpp"

namespace endo::host::calibration {

/// Statistics of a set of tip errors (mm).
struct ErrorStats {
  int count = 0;  ///< errors included
  double rmse_mm = 0;
  double mean_mm = 0;
  double median_mm = 0;
  double p95_mm = 0;
  double max_mm = 0;
};

/// Computes the statistics of distances (mm); all zero for an empty set.
ErrorStats errorStats(std::vector<double> errors_mm);

/// A rotation and a translation: y = rotation * x + translation.
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  /// Applies the transform to a point.
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return rotation * x + translation; }
};

/**
 * The rigid transform minimising sum |to_i - (R from_i + t)|^2 (Kabsch with the reflection
 * fix). Fewer than 3 points, or collinear ones, give the best translation only.
 */
RigidTransform fitRigid(const std::vector<Eigen::Vector3d>& from,
                        const std::vector<Eigen::Vector3d>& to);

/// Errors of one set of rows (a split, a label or all) in the three alignments.
struct SetScore {
  std::string name;  ///< "all", "train", "val", "test", "heldout" (val + test), "label:NAME"
  int rows = 0;      ///< rows in the set
  int failed = 0;    ///< rows the model could not predict
  ErrorStats raw, offset, rigid;
  Eigen::Vector3d mean_offset_mm = Eigen::Vector3d::Zero();  ///< measured - predicted, mean
};

/// One model's score on a dataset.
struct ModelScore {
  ShapeModel model = ShapeModel::kConstantCurvature;
  double robot_length_mm = 0;              ///< for the % figures
  std::vector<SetScore> sets;              ///< all, train, val, test (those with rows), then labels
  RigidTransform registration;             ///< fitted on the training rows
  std::vector<TipPrediction> predictions;  ///< one per dataset row
  double seconds = 0;                      ///< prediction wall time
  /// The set named `name`, or nullptr.
  const SetScore* set(const std::string& name) const;
};

/**
 * Scores predictions (one per row of data, as predictTips() returns them).
 */
ModelScore scorePredictions(const RobotDescription& robot, const Dataset& data, ShapeModel model,
                            std::vector<TipPrediction> predictions);

/// Predicts and scores a dataset with one model (progress per row).
ModelScore evaluateModel(const RobotDescription& robot, const Dataset& data, ShapeModel model,
                         const PredictOptions& options = {}, const RowProgress& progress = {});

/// JSON summary of scores (mm and % of robot length per set and alignment).
nlohmann::json scoresJson(const RobotDescription& robot, const Dataset& data,
                          const std::vector<ModelScore>& scores);

/// A text table of the scores, one line per model and set.
std::string scoresText(const std::vector<ModelScore>& scores);

/**
 * The evaluation figure: the four views of the paper's workspace figure with the measured tips
 * coloured by their error and a line from each to its (rigidly registered) prediction, written
 * to png_path; and beside it (png_path with "-errors" before the extension) the error histogram
 * and the error over time (row order) of each model.
 */
void writeEvaluationFigures(const RobotDescription& robot, const Dataset& data,
                            const std::vector<ModelScore>& scores, const std::string& png_path);

}  // namespace endo::host::calibration
