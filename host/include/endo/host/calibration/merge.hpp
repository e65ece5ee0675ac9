/**
 * @file merge.hpp
 * @brief Merging a tracker trajectory (e.g. a Motive export) into a recording of commands:
 *        by time, with the clock offset between the two estimated, or by frame index from a
 *        sync frame.
 *
 * By time: the recording's rows are taken while the robot holds still (the recorder waits for
 * arrival), so at the right clock offset the tracker is at rest at every row's time stamp and
 * has moved between consecutive rows. The offset is the one, on a grid of one tracker frame
 * over [-max_offset, +max_offset] with at least 90 % of the rows inside the take, that
 * minimises (mean tracker speed at the rows) / (mean distance between consecutive rows'
 * positions); the middle of the plateau around the minimum is taken (the robot holds for a
 * while). Its quality is reported as the speed at the rows against the median speed over all
 * offsets tried (a clear minimum: a small ratio).
 */
#pragma once

#include <string>

#include "endo/host/calibration/dataset.hpp"

namespace endo::host::calibration {

/// How to merge.
struct MergeOptions {
  bool estimate_offset = true;  ///< false: use offset_s as given
  double offset_s = 0;          ///< tracker time = recording time + offset_s
  double max_offset_s = 10;     ///< search range of the estimate
  double window_s = 0.05;       ///< tracked frames within +-window of a row are averaged
  int sync_frame = -1;          ///< >= 0: merge by index, row i <- frame sync_frame + i
};

/// What the merge did.
struct MergeReport {
  double offset_s = 0;                ///< offset used
  double speed_at_rows_mm_per_s = 0;  ///< mean tracker speed at the rows' times (by time)
  double median_speed_mm_per_s = 0;   ///< median of that mean over the offsets tried
  int rows_merged = 0;
  int rows_without_tracking = 0;  ///< rows left out: no valid frame near them (listed by line)
  std::vector<int> lines_without_tracking;
};

/**
 * Fills the tip columns of `recording` from `track` and returns the merged dataset (rows
 * without a tracked frame are left out and reported).
 * @throws DatasetError when the recording has no time column (by time) or nothing merges
 */
Dataset mergeTrack(const Dataset& recording, const TrackerTrack& track, const MergeOptions& options,
                   MergeReport* report);

}  // namespace endo::host::calibration
