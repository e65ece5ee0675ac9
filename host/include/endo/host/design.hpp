/**
 * @file design.hpp
 * @brief Derived build parameters of a robot: what `endo design` prints.
 */
#pragma once

#include <string>
#include <vector>

#include "endo/host/robot_description.hpp"

namespace endo::host {

/// Servo angles a mapping asks of one segment's servos over the design sweep.
struct ServoUse {
  double min_deg = 0;
  double max_deg = 0;
  /// Sweep poses in which one of these servos could not make the pull asked of it (a limit).
  int clamped_poses = 0;
  /// Sweep poses in which a tendon release was cut at a servo limit: the tendon goes slack
  /// instead, which is how the CC mapping's far side works, not a limit problem.
  int slack_poses = 0;
};

/// Build parameters of one segment.
struct SegmentDesign {
  double length_mm = 0;  ///< straight arc length (discs and gaps)
  double max_bend_deg = 0;
  double max_pull_mm = 0;         ///< S_max: paper's boundary pull at max bend
  double cumulative_pull_mm = 0;  ///< sum_{j<=i} S_j,max, the right side of eq. (1)
  double pulley_radius_mm = 0;
  bool pulley_derived = true;        ///< from eq. (1) (else given in the file)
  double tendon_rest_length_mm = 0;  ///< base plate to the anchor disc, straight spine
  ServoUse paper;                    ///< servo angles the paper mapping uses
  ServoUse cc;                       ///< servo angles the constant-curvature mapping uses
};

/// Everything `endo design` reports.
struct DesignReport {
  std::vector<SegmentDesign> segments;
  double spine_length_mm = 0;
  int sweep_poses = 0;  ///< poses in the servo-range sweep
  double bom_total = 0;
};

/**
 * Computes the design report. Servo ranges come from a sweep of theta1 over 0..355 deg in
 * 5 deg steps with every segment at max bend in the same direction (the worst case for the
 * progressive pulls), plus the paper's 1728-motion exploration grid.
 */
DesignReport computeDesign(const RobotDescription& robot);

}  // namespace endo::host
