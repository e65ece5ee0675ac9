/**
 * @file fit.hpp
 * @brief Fitting a model's parameters to a dataset: nonlinear least squares (Ceres), robust
 *        loss, bounds, multi-start, and the identifiability of what was fitted.
 *
 * The residuals are predicted minus measured tip (mm) of every training row, one residual block
 * per row under a robust loss (Huber by default, scale 1 % of the robot's length), so outliers
 * (tracker glitches, a bad row) do not pull the fit. The models are stateful along the rows
 * (warm starts), so one pass predicts every row; derivatives are forward differences of whole
 * passes with each parameter's own step (the models have no analytic Jacobian).
 *
 * Starts: the base placement (when fitted) is first set by a rigid registration (Kabsch) of
 * the uncalibrated predictions onto the measured tips, which removes the non-convex part of
 * the problem; further starts perturb the other parameters randomly within their bounds
 * (fixed seed: reproducible). With --model cosserat a constant-curvature fit runs first and
 * seeds the Cosserat fit.
 *
 * After the fit: standard errors from sigma^2 (J'J)^-1 at the solution (sigma^2 = residual sum
 * of squares / (m - p)), correlation of every pair, and the parameters the data cannot
 * determine (near-null directions of the column-scaled Jacobian).
 */
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/parameters.hpp"
#include "endo/host/calibration/prediction.hpp"

namespace endo::host::calibration {

/// How to fit.
struct FitOptions {
  ShapeModel model = ShapeModel::kConstantCurvature;
  std::vector<std::string> groups{"zeros", "base", "marker"};
  std::string loss = "huber";  ///< "huber", "cauchy", "soft_l1" or "none"
  double loss_scale_mm = 0;    ///< 0: 1 % of the robot's length
  int starts = 3;              ///< multi-start count (the first is the registered initial guess)
  int max_iterations = 100;    ///< per start
  /// Fit on at most this many training rows (evenly spaced, order kept); 0: all. The Cosserat
  /// stage uses min(this, cosserat_rows).
  size_t max_rows = 0;
  size_t cosserat_rows = 300;   ///< rows for the Cosserat stage (each pass solves every row)
  bool stage_with_cc = true;    ///< Cosserat: fit constant curvature first
  bool geometric_first = true;  ///< use single-tendon pulls for initial angles and zeros
  unsigned seed = 1;
  PredictOptions predict;
};

/// One fitted parameter.
struct ParameterEstimate {
  Parameter parameter;
  double initial = 0;
  double value = 0;
  double std_error = 0;    ///< one sigma; infinity when undetermined
  bool determined = true;  ///< false: the data cannot fix it (see FitReport::undetermined)
  bool at_bound = false;   ///< ended on a bound
};

/// A strongly correlated pair of parameters.
struct Correlation {
  std::string a, b;
  double rho = 0;
};

/// Outcome of calibrate().
struct FitReport {
  bool converged = false;
  std::string message;  ///< solver report, or why it failed
  ShapeModel model = ShapeModel::kConstantCurvature;
  std::vector<ParameterEstimate> estimates;
  std::vector<Correlation> correlations;  ///< |rho| > 0.95
  std::vector<std::string> undetermined;  ///< with the motion that would determine them
  std::vector<std::string> notes;         ///< geometric first step, rows left out, ...
  int rows_fitted = 0;
  int rows_left_out = 0;  ///< training rows the model could not predict at the start
  int iterations = 0;     ///< solver iterations over all starts and stages
  int starts_run = 0;
  double seconds = 0;
  double cost_initial = 0;  ///< 1/2 sum of robust losses at the start
  double cost_final = 0;
  RobotDescription calibrated;  ///< the input robot with the fitted values
};

/// Progress lines ("start 2/3: iteration 5, cost ...").
using FitProgress = std::function<void(const std::string&)>;

/**
 * Fits the parameters of options.groups to the training rows of data.
 * @throws std::invalid_argument for unknown groups or a dataset without training rows
 */
FitReport calibrate(const RobotDescription& robot, const Dataset& data, const FitOptions& options,
                    const FitProgress& progress = {});

/**
 * Geometric first step: from rows in which exactly one tendon is pulled (others within
 * 0.05 mm of zero), estimates each such tendon's angle offset (direction of the tip's lateral
 * motion in the robot frame, after registering the base) and its zero offset (the pull at which
 * the tip starts to move, from a line through lateral displacement against pull). Writes the
 * estimates into robot (only for tendons with at least 3 such rows) and returns one note per
 * tendon estimated.
 */
std::vector<std::string> singleTendonFirstStep(
    RobotDescription& robot, const Dataset& data,
    const std::vector<mechanics::TendonValues>& displacements, bool angles, bool zeros);

}  // namespace endo::host::calibration
