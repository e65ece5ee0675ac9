/**
 * @file robot_writer.hpp
 * @brief Writing fitted values into a robot file: the user's file, its comments and layout
 *        kept, each fitted key replaced in place (or added to its table, or its table added)
 *        with a comment naming the dataset, the date, the standard errors and the RMSEs.
 */
#pragma once

#include <string>
#include <vector>

#include "endo/host/calibration/fit.hpp"

namespace endo::host::calibration {

/// What every written value's comment says.
struct CalibrationStamp {
  std::string dataset;         ///< file name of the dataset
  std::string date;            ///< ISO date (YYYY-MM-DD)
  std::string model;           ///< model fitted ("cc", "pcc", "cosserat")
  double train_rmse_mm = 0;    ///< offset-removed RMSE on the training rows after the fit
  double heldout_rmse_mm = 0;  ///< offset-removed RMSE on the held-out rows (negative: none)
};

/**
 * The robot file text with the fitted values written in.
 * @param text       the original robot file
 * @param calibrated the fitted description (values are read from it)
 * @param estimates  the fitted parameters (their keys are written, with their standard errors)
 * @throws std::runtime_error when a key cannot be placed (e.g. the file uses an inline table
 *         for it)
 */
std::string writeCalibratedRobotText(const std::string& text, const RobotDescription& calibrated,
                                     const std::vector<ParameterEstimate>& estimates,
                                     const CalibrationStamp& stamp);

/// The values of one robot-file key in a description (one per array element, or one).
std::vector<double> keyValues(const RobotDescription& robot, const std::string& table, int segment,
                              const std::string& key);

}  // namespace endo::host::calibration
