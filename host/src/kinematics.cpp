#include "endo/host/kinematics.hpp"

#include <algorithm>
#include <cmath>

#include "endo/core/angles.h"

namespace endo::host {

double sinc(double x) {
  if (std::abs(x) < 1e-4) {
    const double x2 = x * x;
    return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
  }
  return std::sin(x) / x;
}

double cosc(double x) {
  if (std::abs(x) < 1e-4) {
    const double x2 = x * x;
    return x / 2.0 - x * x2 / 24.0;
  }
  return (1.0 - std::cos(x)) / x;
}

Frame arcFrame(double theta1_rad, double theta2_rad, double length_mm, double s_mm) {
  // Bending angle accumulated up to s; the arc lies in the plane at angle theta1.
  const double angle = length_mm > 0 ? theta2_rad * s_mm / length_mm : 0.0;
  const double c1 = std::cos(theta1_rad);
  const double s1 = std::sin(theta1_rad);
  // p = s * [(1 - cos a)/a cos t1, (1 - cos a)/a sin t1, sin a / a]
  const double radial = s_mm * cosc(angle);
  Frame frame = Frame::Identity();
  frame.translation() = Eigen::Vector3d(radial * c1, radial * s1, s_mm * sinc(angle));
  const Eigen::AngleAxisd to_plane(theta1_rad, Eigen::Vector3d::UnitZ());
  const Eigen::AngleAxisd bend(angle, Eigen::Vector3d::UnitY());
  frame.linear() = (to_plane * bend * to_plane.inverse()).toRotationMatrix();
  return frame;
}

SpineFrames forwardKinematics(const RobotConfig& robot, const Pose& pose) {
  SpineFrames out;
  Frame base = Frame::Identity();
  for (int i = 0; i < robot.segment_count; ++i) {
    const SegmentConfig& segment = robot.segments[i];
    const double length = segmentLength_mm(segment);
    const double pitch = segment.gap_mm + segment.disc_height_mm;
    for (int d = 1; d <= segment.disc_count; ++d) {
      out.discs.push_back(base *
                          arcFrame(pose.theta1_rad[i], pose.theta2_rad[i], length, d * pitch));
      out.segment_of_disc.push_back(i);
    }
    base = base * arcFrame(pose.theta1_rad[i], pose.theta2_rad[i], length, length);
    out.segment_ends.push_back(base);
  }
  out.tip = base;
  return out;
}

Frame tipFrame(const RobotConfig& robot, const Pose& pose) {
  Frame base = Frame::Identity();
  for (int i = 0; i < robot.segment_count; ++i) {
    const double length = segmentLength_mm(robot.segments[i]);
    base = base * arcFrame(pose.theta1_rad[i], pose.theta2_rad[i], length, length);
  }
  return base;
}

std::vector<Eigen::Vector3d> backbonePolyline(const RobotConfig& robot, const Pose& pose,
                                              int samples_per_segment) {
  std::vector<Eigen::Vector3d> points{Eigen::Vector3d::Zero()};
  Frame base = Frame::Identity();
  for (int i = 0; i < robot.segment_count; ++i) {
    const double length = segmentLength_mm(robot.segments[i]);
    for (int k = 1; k <= samples_per_segment; ++k) {
      const double s = length * k / samples_per_segment;
      points.push_back(
          (base * arcFrame(pose.theta1_rad[i], pose.theta2_rad[i], length, s)).translation());
    }
    base = base * arcFrame(pose.theta1_rad[i], pose.theta2_rad[i], length, length);
  }
  return points;
}

}  // namespace endo::host

namespace endo::host {

namespace {

constexpr double kHalfPiHi = 1.57079632679489655800e+00;  // pi/2 split for exact reduction
constexpr double kHalfPiLo = 6.12323399573676603587e-17;
constexpr double kTwoOverPi = 0.63661977236758134308;

// sin and cos of any angle: reduced to [-pi/4, pi/4] by quadrant, Taylor series to 1e-16.
inline void fastSinCos(double a, double& s, double& c) {
  const double t = a * kTwoOverPi;
  const long long k = static_cast<long long>(t >= 0 ? t + 0.5 : t - 0.5);
  const double kd = static_cast<double>(k);
  const double r = (a - kd * kHalfPiHi) - kd * kHalfPiLo;
  const double r2 = r * r;
  const double sr =
      r * (1.0 +
           r2 * (-1.0 / 6 +
                 r2 * (1.0 / 120 +
                       r2 * (-1.0 / 5040 +
                             r2 * (1.0 / 362880 + r2 * (-1.0 / 39916800 +
                                                        r2 * (1.0 / 6227020800.0 +
                                                              r2 * (-1.0 / 1307674368000.0))))))));
  const double cr =
      1.0 +
      r2 * (-0.5 +
            r2 * (1.0 / 24 +
                  r2 * (-1.0 / 720 +
                        r2 * (1.0 / 40320 + r2 * (-1.0 / 3628800 +
                                                  r2 * (1.0 / 479001600.0 +
                                                        r2 * (-1.0 / 87178291200.0 +
                                                              r2 * (1.0 / 20922789888000.0))))))));
  const unsigned q = static_cast<unsigned>(k) & 3u;
  const double sq = (q & 1u) ? cr : sr;
  const double cq = (q & 1u) ? sr : cr;
  s = (q & 2u) ? -sq : sq;
  c = ((q + 1u) & 2u) ? -cq : cq;
}

// g = sin(x)/x and f = (1 - cos x)/x^2 from the half angle h = x/2 in [0, pi/2]:
// g = sinc(h) cos(h), f = sinc(h)^2 / 2. Taylor series of sinc(h) and cos(h) to 1e-16.
inline void arcFactors(double x2, double& g, double& f) {
  const double h2 = 0.25 * x2;
  const double sinc_h =
      1.0 +
      h2 * (-1.0 / 6 +
            h2 * (1.0 / 120 +
                  h2 * (-1.0 / 5040 +
                        h2 * (1.0 / 362880 +
                              h2 * (-1.0 / 39916800 +
                                    h2 * (1.0 / 6227020800.0 +
                                          h2 * (-1.0 / 1307674368000.0 +
                                                h2 * (1.0 / 355687428096000.0 +
                                                      h2 * (-1.0 / 121645100408832000.0)))))))));
  const double cos_h =
      1.0 +
      h2 * (-0.5 +
            h2 * (1.0 / 24 +
                  h2 * (-1.0 / 720 +
                        h2 * (1.0 / 40320 +
                              h2 * (-1.0 / 3628800 +
                                    h2 * (1.0 / 479001600.0 +
                                          h2 * (-1.0 / 87178291200.0 +
                                                h2 * (1.0 / 20922789888000.0 +
                                                      h2 * (-1.0 / 6402373705728000.0 +
                                                            h2 * (1.0 /
                                                                  2432902008176640000.0))))))))));
  g = sinc_h * cos_h;
  f = 0.5 * sinc_h * sinc_h;
}

}  // namespace

void tipPositions(const RobotConfig& robot, const Pose* poses, std::size_t count, double* xyz_mm) {
  const int n = robot.segment_count;
  double length[kMaxSegments];
  for (int i = 0; i < n; ++i) length[i] = segmentLength_mm(robot.segments[i]);
  for (std::size_t k = 0; k < count; ++k) {
    const Pose& pose = poses[k];
    bool in_range = true;
    for (int i = 0; i < n; ++i) in_range &= std::abs(pose.theta2_rad[i]) <= kPi;
    if (!in_range) {
      const Eigen::Vector3d p = tipFrame(robot, pose).translation();
      xyz_mm[3 * k] = p.x();
      xyz_mm[3 * k + 1] = p.y();
      xyz_mm[3 * k + 2] = p.z();
      continue;
    }
    // From the tip segment down: q is the tip in the frame of segment i's base.
    double qx = 0, qy = 0, qz = 0;
    for (int i = n - 1; i >= 0; --i) {
      double s1, c1;
      fastSinCos(pose.theta1_rad[i], s1, c1);
      const double t2 = pose.theta2_rad[i];
      const double bx = t2 * c1, by = t2 * s1;
      const double x2 = t2 * t2;
      double g, f;
      arcFactors(x2, g, f);
      // R q = q + g (w x q) + f w x (w x q), w = (-by, bx, 0).
      const double d = bx * qx + by * qy;
      const double rx = qx + g * bx * qz - f * bx * d;
      const double ry = qy + g * by * qz - f * by * d;
      const double rz = qz - g * d - f * x2 * qz;
      const double l = length[i];
      qx = l * bx * f + rx;
      qy = l * by * f + ry;
      qz = l * g + rz;
    }
    xyz_mm[3 * k] = qx;
    xyz_mm[3 * k + 1] = qy;
    xyz_mm[3 * k + 2] = qz;
  }
}

double lowestBackboneZ_mm(const RobotConfig& robot, const Pose& pose, int samples_per_segment) {
  double min_z = 0;
  for (const Eigen::Vector3d& p : backbonePolyline(robot, pose, samples_per_segment)) {
    min_z = std::min(min_z, p.z());
  }
  return min_z;
}

}  // namespace endo::host
