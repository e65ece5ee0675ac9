/**
 * @file kinematics.hpp
 * @brief Closed-form constant-curvature forward kinematics for n segments.
 *
 * Each segment bends as one circular arc of its full length (discs and gaps) with bending
 * direction theta1 and bending angle theta2, measured in the frame of the segment's base (the
 * top face of the previous segment's last disc). The arc's frame is
 * T(s) = [Rz(theta1) Ry(kappa s) Rz(-theta1), p(s)] with no twist, so the tendon holes keep
 * their angles from disc to disc, the assumption the core's constant-curvature tendon mapping
 * makes too. Written with sin(x)/x and (1 - cos x)/x, evaluated by series near x = 0: exact
 * and smooth at theta2 = 0, no division by zero.
 */
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "endo/core/robot_config.h"

namespace endo::host {

/// A rigid frame: rotation and position (mm) in the base frame.
using Frame = Eigen::Isometry3d;

/// sin(x)/x, accurate and smooth everywhere.
double sinc(double x);
/// (1 - cos x)/x, accurate and smooth everywhere (0 at x = 0).
double cosc(double x);

/**
 * Frame at arc length s along one constant-curvature segment, relative to its base.
 * @param theta1_rad bending direction
 * @param theta2_rad bending angle of the whole segment
 * @param length_mm  arc length of the segment
 * @param s_mm       arc length at which to evaluate (0..length_mm)
 */
Frame arcFrame(double theta1_rad, double theta2_rad, double length_mm, double s_mm);

/// Frames of a spine: one per disc (its top face), base to tip.
struct SpineFrames {
  std::vector<Frame> discs;         ///< every disc's top-face frame, segment by segment
  std::vector<int> segment_of_disc; ///< segment index of each entry in discs
  std::vector<Frame> segment_ends;  ///< frame at the end of each segment
  Frame tip = Frame::Identity();    ///< end of the last segment
};

/// Forward kinematics of every disc and the tip for a configuration.
SpineFrames forwardKinematics(const RobotConfig& robot, const Pose& pose);

/// Only the tip frame (no per-disc output): the fast path for workspace sampling.
Frame tipFrame(const RobotConfig& robot, const Pose& pose);

/**
 * Tip positions of many configurations at once, the batch fast path (workspace sampling, IK
 * multi-start, calibration sweeps): no allocation, no frames, closed form. Each segment is
 * written in its bending vector b = theta2 (cos theta1, sin theta1): the arc's end is
 * L (bx f, by f, g) and its rotation I + g W + f W^2 (Rodrigues, W = [(-by, bx, 0)]x) with
 * g = sin(theta2)/theta2 and f = (1 - cos theta2)/theta2^2, evaluated by polynomials from the
 * half angle (no division, no branch at theta2 = 0). Agrees with tipFrame() to 1e-12 mm
 * relative for |theta2| <= pi; larger bends take tipFrame()'s path.
 * @param robot    segments (lengths)
 * @param poses    `count` configurations
 * @param count    number of configurations
 * @param xyz_mm   output, 3 * count values: x, y, z of each tip in the base frame
 */
void tipPositions(const RobotConfig& robot, const Pose* poses, std::size_t count, double* xyz_mm);

/**
 * Lowest point of the commanded (constant-curvature) backbone: the base-plane rule of the
 * paper's exploration (a motion with a point below z = 0 is never commanded) checked at
 * `samples_per_segment` points per segment, as the workspace does.
 */
double lowestBackboneZ_mm(const RobotConfig& robot, const Pose& pose, int samples_per_segment);

/// Margin below z = 0 that still counts as on the base plane (rounding), mm.
constexpr double kBasePlaneTolerance_mm = 1e-9;

/// Points along the backbone, `samples_per_segment` per segment plus the base, for drawing.
std::vector<Eigen::Vector3d> backbonePolyline(const RobotConfig& robot, const Pose& pose,
                                              int samples_per_segment);

}  // namespace endo::host
