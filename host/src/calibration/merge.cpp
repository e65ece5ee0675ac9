// Merging tracker trajectories into recordings (merge.hpp).
#include "endo/host/calibration/merge.hpp"

#include <algorithm>
#include <cmath>

namespace endo::host::calibration {

namespace {

// Mean of the valid frames within [t - w, t + w]; false when there is none.
bool positionAt(const TrackerTrack& track, double t, double w, Eigen::Vector3d& out) {
  const auto lo = std::lower_bound(track.time_s.begin(), track.time_s.end(), t - w);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (auto it = lo; it != track.time_s.end() && *it <= t + w; ++it) {
    const size_t i = static_cast<size_t>(it - track.time_s.begin());
    if (!track.valid[i]) continue;
    sum += track.position_mm[i];
    ++n;
  }
  if (n == 0) return false;
  out = sum / n;
  return true;
}

// Tracker speed near t (central difference over the valid frames around it), mm/s.
bool speedAt(const TrackerTrack& track, double t, double& speed) {
  const size_t n = track.time_s.size();
  size_t i = static_cast<size_t>(std::lower_bound(track.time_s.begin(), track.time_s.end(), t) -
                                 track.time_s.begin());
  if (i == 0 || i + 1 >= n) return false;
  if (!track.valid[i - 1] || !track.valid[i + 1]) return false;
  const double dt = track.time_s[i + 1] - track.time_s[i - 1];
  if (dt <= 0) return false;
  speed = (track.position_mm[i + 1] - track.position_mm[i - 1]).norm() / dt;
  return true;
}

}  // namespace

Dataset mergeTrack(const Dataset& recording, const TrackerTrack& track, const MergeOptions& options,
                   MergeReport* report) {
  MergeReport r;
  Dataset out = recording;
  out.rows.clear();
  out.has_tip = true;
  if (options.sync_frame >= 0) {
    for (size_t i = 0; i < recording.rows.size(); ++i) {
      const size_t f = static_cast<size_t>(options.sync_frame) + i;
      if (f >= track.frame.size() || !track.valid[f]) {
        ++r.rows_without_tracking;
        r.lines_without_tracking.push_back(recording.rows[i].line);
        continue;
      }
      Sample s = recording.rows[i];
      s.tip_mm = track.position_mm[f];
      out.rows.push_back(s);
    }
  } else {
    if (!recording.has_time) {
      throw DatasetError(recording.source +
                         ": merging by time needs a time_s column (or merge by index)");
    }
    double offset = options.offset_s;
    if (options.estimate_offset && track.time_s.size() > 2) {
      const double step = std::max(1e-3, (track.time_s.back() - track.time_s.front()) /
                                             static_cast<double>(track.time_s.size() - 1));
      std::vector<double> offsets, means, speeds;
      for (double d = -options.max_offset_s; d <= options.max_offset_s + 1e-12; d += step) {
        double sum = 0, steps = 0;
        int n = 0, n_steps = 0;
        Eigen::Vector3d last;
        bool has_last = false;
        for (const Sample& s : recording.rows) {
          double v = 0;
          if (speedAt(track, s.time_s + d, v)) {
            sum += v;
            ++n;
          }
          Eigen::Vector3d p;
          if (positionAt(track, s.time_s + d, options.window_s, p)) {
            if (has_last) {
              steps += (p - last).norm();
              ++n_steps;
            }
            last = p;
            has_last = true;
          }
        }
        // Every row must fall inside the take.
        if (n == 0 || n < static_cast<int>(recording.rows.size()) * 9 / 10 || n_steps == 0)
          continue;
        // Still at the rows, and moved between them (a still stretch before or after the
        // motions would otherwise look just as good).
        speeds.push_back(sum / n);
        sum = (sum / n) / std::max(1e-9, steps / n_steps);
        offsets.push_back(d);
        means.push_back(sum);
      }
      if (means.empty()) {
        throw DatasetError(
            track.source +
            ": the tracker's time span does not cover the recording at any offset within " +
            std::to_string(options.max_offset_s) + " s");
      }
      const size_t best =
          static_cast<size_t>(std::min_element(means.begin(), means.end()) - means.begin());
      std::vector<double> sorted = means;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                       sorted.end());
      r.median_speed_mm_per_s = sorted[sorted.size() / 2];
      r.speed_at_rows_mm_per_s = means[best];
      // The robot holds for a while at every row, so the minimum is a plateau: take its middle.
      const double level = means[best] + 0.05 * (r.median_speed_mm_per_s - means[best]);
      size_t lo = best, hi = best;
      while (lo > 0 && means[lo - 1] <= level) --lo;
      while (hi + 1 < means.size() && means[hi + 1] <= level) ++hi;
      offset = 0.5 * (offsets[lo] + offsets[hi]);
    }
    r.offset_s = offset;
    for (const Sample& row : recording.rows) {
      Eigen::Vector3d p;
      if (!positionAt(track, row.time_s + offset, options.window_s, p)) {
        ++r.rows_without_tracking;
        r.lines_without_tracking.push_back(row.line);
        continue;
      }
      Sample s = row;
      s.tip_mm = p;
      out.rows.push_back(s);
    }
  }
  r.rows_merged = static_cast<int>(out.rows.size());
  if (out.rows.empty())
    throw DatasetError(track.source + ": no row of " + recording.source + " has a tracked frame");
  if (report) *report = r;
  return out;
}

}  // namespace endo::host::calibration
