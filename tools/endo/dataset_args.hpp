/**
 * @file dataset_args.hpp
 * @brief What `endo evaluate` and `endo calibrate` share: loading a dataset given on the
 *        command line (own layout or --mapping FILE) and the row progress line.
 */
#pragma once

#include <string>

#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/prediction.hpp"

namespace endo::tool {

/**
 * Reads DATASET in the toolkit's layout, or through a mapping file when mapping_path is not
 * empty. A DatasetError is printed ("endo: FILE:LINE:COL: ...") and ends the command with
 * kExitFailed (1).
 */
host::calibration::Dataset loadDatasetArg(const std::string& path, const std::string& mapping_path,
                                          const host::RobotDescription& robot);

/// A progress callback printing "\r  WHAT: done / total rows" to stderr (nothing when quiet).
host::calibration::RowProgress rowProgress(const std::string& what, bool quiet);

}  // namespace endo::tool
