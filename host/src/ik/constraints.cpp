#include "endo/host/ik/constraints.hpp"

#include <cmath>
#include <cstdio>

#include "endo/core/angles.h"
#include "endo/host/ik/tip_model.hpp"
#include "endo/host/kinematics.hpp"

namespace endo::host::ik {

namespace {

int tendonTotal(const RobotConfig& robot) {
  int n = 0;
  for (int i = 0; i < robot.segment_count; ++i) n += robot.segments[i].tendon_count;
  return n;
}

// Shortening of tendon k of segment i along the constant-curvature path (mm), what a taut
// tendon must be pulled by: sum_{j<=i} r theta2_j cos(theta1_j - beta).
double ccShortening_mm(const RobotConfig& robot, const Pose& pose, int i, int k) {
  const TendonConfig& t = robot.segments[i].tendons[k];
  double s = 0;
  for (int j = 0; j <= i; ++j) {
    s += t.offset_mm * pose.theta2_rad[j] *
         std::cos(static_cast<double>(pose.theta1_rad[j]) - t.angle_rad);
  }
  return s;
}

}  // namespace

double pullingLimit_mm(const ServoConfig& servo) {
  const float limit = servo.direction >= 0 ? servo.max_angle_deg : servo.min_angle_deg;
  return servoAngleToPull_mm(servo, limit);
}

ConstraintReport checkCommand(const RobotConfig& robot, const Pose& pose,
                              const ConstraintOptions& options) {
  ConstraintReport r;
  char text[200];
  auto violate = [&r](const char* what) {
    if (r.feasible) r.violation = what;
    r.feasible = false;
  };
  const MappingStatus status = tendonPulls(options.mapping, robot, pose, r.pulls);
  if (status != MappingStatus::kOk) {
    violate("the mapping cannot be applied to this robot");
    return r;
  }
  pullsToServoTargets(robot, r.pulls, r.servos);
  for (int i = 0; i < robot.segment_count; ++i) {
    const double excess = pose.theta2_rad[i] - robot.segments[i].max_bend_rad;
    if (excess > 1e-6 || pose.theta2_rad[i] < 0) {
      r.max_bend_excess_rad = std::max(r.max_bend_excess_rad, excess);
      std::snprintf(text, sizeof text, "segment %d: theta2 %.3f deg outside [0, %.3f] deg", i + 1,
                    pose.theta2_rad[i] * 57.29577951, robot.segments[i].max_bend_rad * 57.29577951);
      violate(text);
    }
    for (int k = 0; k < robot.segments[i].tendon_count; ++k) {
      const ServoConfig& servo = robot.segments[i].tendons[k].servo;
      const ServoTarget& target = r.servos.servo[i][k];
      const double achieved = servoAngleToPull_mm(servo, target.angle_deg);
      const double asked = r.pulls.pull_mm[i][k];
      if (target.limit != kWithinLimits) {
        if (asked > achieved + 1e-3) {
          ++r.over_limit;
          if (options.servo_limits) {
            std::snprintf(text, sizeof text,
                          "segment %d tendon %d (channel %d): servo limit, asked to pull %.3f mm, "
                          "reaches %.3f mm",
                          i + 1, k, servo.channel, asked, achieved);
            violate(text);
          }
        } else {
          ++r.held;
        }
      }
      const double needed = ccShortening_mm(robot, pose, i, k);
      if (needed > 0 && achieved < needed - options.slack_tolerance_mm) {
        ++r.slack;
        if (options.slack) {
          std::snprintf(text, sizeof text,
                        "segment %d tendon %d (channel %d): slack, pulled %.3f mm where the path "
                        "needs %.3f mm",
                        i + 1, k, servo.channel, achieved, needed);
          violate(text);
        }
      }
    }
  }
  r.min_z_mm = lowestBackboneZ_mm(robot, pose, options.backbone_samples);
  if (options.base_plane && r.min_z_mm < -kBasePlaneTolerance_mm) {
    std::snprintf(text, sizeof text, "the backbone dips %.3f mm below the base plane", -r.min_z_mm);
    violate(text);
  }
  return r;
}

BendingConstraints::BendingConstraints(const RobotConfig& robot, const ConstraintOptions& options)
    : robot_(robot), options_(options) {
  const int total = tendonTotal(robot);
  limit_mm_.resize(total);
  cc_pull_ = Eigen::MatrixXd::Zero(total, 2 * robot.segment_count);
  int row = 0;
  for (int i = 0; i < robot.segment_count; ++i) {
    for (int k = 0; k < robot.segments[i].tendon_count; ++k, ++row) {
      const TendonConfig& t = robot.segments[i].tendons[k];
      limit_mm_[row] = pullingLimit_mm(t.servo);
      for (int j = 0; j <= i; ++j) {
        cc_pull_(row, 2 * j) = t.offset_mm * std::cos(static_cast<double>(t.angle_rad));
        cc_pull_(row, 2 * j + 1) = t.offset_mm * std::sin(static_cast<double>(t.angle_rad));
      }
    }
  }
}

void BendingConstraints::servoValues(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  if (options_.mapping == Mapping::kConstantCurvature) {
    g = limit_mm_ - cc_pull_ * x;
    return;
  }
  TendonPulls pulls{};
  tendonPulls(options_.mapping, robot_, poseFromBending(robot_, x), pulls);
  g.resize(limit_mm_.size());
  int row = 0;
  for (int i = 0; i < robot_.segment_count; ++i)
    for (int k = 0; k < robot_.segments[i].tendon_count; ++k, ++row)
      g[row] = limit_mm_[row] - pulls.pull_mm[i][k];
}

double BendingConstraints::pointZ(const Eigen::VectorXd& x, int segment, double fraction) const {
  Frame base = Frame::Identity();
  for (int i = 0; i <= segment; ++i) {
    const double length = segmentLength_mm(robot_.segments[i]);
    const double t1 = std::atan2(x[2 * i + 1], x[2 * i]);
    const double t2 = std::hypot(x[2 * i], x[2 * i + 1]);
    base = base * arcFrame(t1, t2, length, i == segment ? fraction * length : length);
  }
  return base.translation().z();
}

void BendingConstraints::lowestArcPoints(const Eigen::VectorXd& x, double low[]) const {
  // Along an arc of bend theta and radius rho = L / theta from its base frame (R, p), the
  // height is z(phi) = p_z + rho (w (1 - cos phi) + v sin phi), phi in [0, theta], with
  // w = (R (cos t1, sin t1, 0))_z and v = (R e3)_z: its minimum is at an end or where
  // w sin phi + v cos phi = 0. Exact, O(1) per segment: the cheap test before sampling.
  Frame base = Frame::Identity();
  for (int i = 0; i < robot_.segment_count; ++i) {
    const double length = segmentLength_mm(robot_.segments[i]);
    const double t1 = std::atan2(x[2 * i + 1], x[2 * i]);
    const double t2 = std::hypot(x[2 * i], x[2 * i + 1]);
    const Eigen::Vector3d radial = base.linear() * Eigen::Vector3d(std::cos(t1), std::sin(t1), 0);
    const double w = radial.z(), v = base.linear()(2, 2), z0 = base.translation().z();
    double lowest = std::min(z0, z0 + length * v);  // straight-line estimate for tiny bends
    if (t2 > 1e-9) {
      const double rho = length / t2;
      auto z = [&](double phi) { return z0 + rho * (w * (1 - std::cos(phi)) + v * std::sin(phi)); };
      lowest = std::min(z(0), z(t2));
      double phi = std::atan2(-v, w);  // a critical point; others differ by pi
      for (int k = 0; k < 3; ++k, phi += kPi) {
        const double p = phi < 0 ? phi + 2 * kPi : phi;
        if (p <= t2) lowest = std::min(lowest, z(p));
      }
    }
    low[i] = lowest;
    base = base * arcFrame(t1, t2, length, length);
  }
}

void BendingConstraints::active(const Eigen::VectorXd& x, double activation,
                                std::vector<double>& values,
                                std::vector<Eigen::VectorXd>& gradients) const {
  values.clear();
  gradients.clear();
  const int n = static_cast<int>(x.size());
  const double h = 1e-3;  // rad: large against the paper mapping's 1 um / 1e-4 rad rounding
  if (options_.servo_limits) {
    Eigen::VectorXd g;
    servoValues(x, g);
    for (int row = 0; row < g.size(); ++row) {
      if (g[row] >= activation) continue;
      values.push_back(g[row]);
      if (options_.mapping == Mapping::kConstantCurvature) {
        gradients.push_back(-cc_pull_.row(row).transpose());
        continue;
      }
      Eigen::VectorXd grad(n);
      for (int v = 0; v < n; ++v) {
        Eigen::VectorXd xp = x, xm = x;
        xp[v] += h;
        xm[v] -= h;
        Eigen::VectorXd gp, gm;
        servoValues(xp, gp);
        servoValues(xm, gm);
        grad[v] = (gp[row] - gm[row]) / (2 * h);
      }
      gradients.push_back(grad);
    }
  }
  if (options_.base_plane) {
    const int samples = options_.backbone_samples;
    double low[kMaxSegments];
    lowestArcPoints(x, low);
    for (int i = 0; i < robot_.segment_count; ++i) {
      if (low[i] >= activation) continue;  // the whole arc is clear: no sample can be active
      for (int s = 1; s <= samples; ++s) {
        const double fraction = static_cast<double>(s) / samples;
        const double z = pointZ(x, i, fraction);
        if (z >= activation) continue;
        values.push_back(z);
        Eigen::VectorXd grad(n);
        for (int v = 0; v < n; ++v) {
          Eigen::VectorXd xp = x, xm = x;
          xp[v] += 1e-6;
          xm[v] -= 1e-6;
          grad[v] = (pointZ(xp, i, fraction) - pointZ(xm, i, fraction)) / 2e-6;
        }
        gradients.push_back(grad);
      }
    }
  }
}

}  // namespace endo::host::ik

namespace endo::host::ik {

void BendingConstraints::pulls(const Eigen::VectorXd& x, Eigen::VectorXd& pull_mm,
                               Eigen::MatrixXd& jacobian) const {
  Eigen::VectorXd g;
  servoValues(x, g);
  pull_mm = limit_mm_ - g;
  if (options_.mapping == Mapping::kConstantCurvature) {
    jacobian = cc_pull_;
    return;
  }
  const double h = 1e-3;
  jacobian.resize(limit_mm_.size(), x.size());
  for (int v = 0; v < x.size(); ++v) {
    Eigen::VectorXd xp = x, xm = x, gp, gm;
    xp[v] += h;
    xm[v] -= h;
    servoValues(xp, gp);
    servoValues(xm, gm);
    jacobian.col(v) = (gm - gp) / (2 * h);
  }
}

void BendingConstraints::pullRange(Eigen::VectorXd& lower_mm, Eigen::VectorXd& upper_mm) const {
  lower_mm.resize(limit_mm_.size());
  upper_mm = limit_mm_;
  int row = 0;
  for (int i = 0; i < robot_.segment_count; ++i) {
    for (int k = 0; k < robot_.segments[i].tendon_count; ++k, ++row) {
      const ServoConfig& servo = robot_.segments[i].tendons[k].servo;
      lower_mm[row] = servoAngleToPull_mm(
          servo, servo.direction >= 0 ? servo.min_angle_deg : servo.max_angle_deg);
    }
  }
}

}  // namespace endo::host::ik
