#include "endo/host/ik/tip_model.hpp"

#include <cmath>
#include <vector>

#include "endo/core/angles.h"
#include "endo/host/kinematics.hpp"

namespace endo::host::ik {

namespace {

/// A rigid motion (R, p) and its derivatives with respect to one segment's (bx, by).
struct Rigid {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

// NOLINTNEXTLINE(bugprone-reserved-identifier): clang-tidy flags the implicit copy of d[2]
struct RigidWithDerivative {
  Rigid t;
  Rigid d[2];  // d/dbx, d/dby (R and p parts; d[k].R is not a rotation)
};

Rigid compose(const Rigid& a, const Rigid& b) { return {a.R * b.R, a.p + a.R * b.p}; }

// Product rule: d(a b) = (da.R b.R + a.R db.R, da.p + da.R b.p + a.R db.p).
RigidWithDerivative compose(const RigidWithDerivative& a, const RigidWithDerivative& b) {
  RigidWithDerivative out;
  out.t = compose(a.t, b.t);
  for (int k = 0; k < 2; ++k) {
    out.d[k].R = a.d[k].R * b.t.R + a.t.R * b.d[k].R;
    out.d[k].p = a.d[k].p + a.d[k].R * b.t.p + a.t.R * b.d[k].p;
  }
  return out;
}

Eigen::Matrix3d skew(double x, double y, double z) {
  Eigen::Matrix3d m;
  m << 0, -z, y, z, 0, -x, -y, x, 0;
  return m;
}

// g = sin t / t, f = (1 - cos t)/t^2, gp = g'(t)/t, fp = f'(t)/t; series below 0.05 rad, where
// the closed forms cancel (their errors there are ~1e-12; the series' are ~1e-17).
void arcFactors(double t2, double& g, double& f, double& gp, double& fp) {
  if (t2 < 0.0025) {
    g = 1 - t2 / 6 + t2 * t2 / 120 - t2 * t2 * t2 / 5040;
    f = 0.5 - t2 / 24 + t2 * t2 / 720 - t2 * t2 * t2 / 40320;
    gp = -1.0 / 3 + t2 / 30 - t2 * t2 / 840;
    fp = -1.0 / 12 + t2 / 180 - t2 * t2 / 6720;
    return;
  }
  const double t = std::sqrt(t2);
  const double s = std::sin(t), c = std::cos(t);
  g = s / t;
  f = (1 - c) / t2;
  gp = (t * c - s) / (t2 * t);
  fp = (t * s - 2 * (1 - c)) / (t2 * t2);
}

// One constant-curvature arc of length L and bending vector (bx, by), with derivatives.
RigidWithDerivative arc(double bx, double by, double length_mm) {
  const double t2 = bx * bx + by * by;
  double g, f, gp, fp;
  arcFactors(t2, g, f, gp, fp);
  const Eigen::Matrix3d W = skew(-by, bx, 0);
  const Eigen::Matrix3d W2 = W * W;
  RigidWithDerivative out;
  out.t.R = Eigen::Matrix3d::Identity() + g * W + f * W2;
  out.t.p = length_mm * Eigen::Vector3d(bx * f, by * f, g);
  const Eigen::Matrix3d E[2] = {skew(0, 1, 0), skew(-1, 0, 0)};  // dW/dbx, dW/dby
  const double b[2] = {bx, by};
  for (int k = 0; k < 2; ++k) {
    out.d[k].R = gp * b[k] * W + g * E[k] + fp * b[k] * W2 + f * (E[k] * W + W * E[k]);
  }
  out.d[0].p = length_mm * Eigen::Vector3d(f + bx * bx * fp, bx * by * fp, bx * gp);
  out.d[1].p = length_mm * Eigen::Vector3d(bx * by * fp, f + by * by * fp, by * gp);
  return out;
}

// A whole segment: one arc (cc), or disc_count cells of a gap arc then a rigid disc (pcc).
RigidWithDerivative segmentMotion(const SegmentConfig& segment, double bx, double by, bool pcc) {
  if (!pcc) return arc(bx, by, segmentLength_mm(segment));
  const int n = segment.disc_count;
  RigidWithDerivative cell = arc(bx / n, by / n, segment.gap_mm);
  const Eigen::Vector3d disc(0, 0, segment.disc_height_mm);
  cell.t.p += cell.t.R * disc;
  for (int k = 0; k < 2; ++k) {
    cell.d[k].p = (cell.d[k].p + cell.d[k].R * disc) / n;
    cell.d[k].R /= n;
  }
  RigidWithDerivative out = cell;
  for (int m = 1; m < n; ++m) out = compose(out, cell);
  return out;
}

TipState chainTip(const RobotConfig& robot, const Eigen::VectorXd& x, bool pcc,
                  TipJacobian* jacobian) {
  const int n = robot.segment_count;
  RigidWithDerivative seg[kMaxSegments];
  for (int i = 0; i < n; ++i)
    seg[i] = segmentMotion(robot.segments[i], x[2 * i], x[2 * i + 1], pcc);
  // after[i] = T_{i+1} ... T_{n-1}: the tip in the frame at the end of segment i.
  Rigid after[kMaxSegments + 1];
  for (int i = n - 1; i >= 0; --i) after[i] = compose(seg[i].t, after[i + 1]);
  TipState tip;
  tip.position_mm = after[0].p;
  tip.axis = after[0].R.col(2);
  if (jacobian) {
    jacobian->resize(6, 2 * n);
    Eigen::Matrix3d before = Eigen::Matrix3d::Identity();  // rotation of segment i's base
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 2; ++k) {
        const Rigid& d = seg[i].d[k];
        jacobian->block<3, 1>(0, 2 * i + k) = before * (d.p + d.R * after[i + 1].p);
        jacobian->block<3, 1>(3, 2 * i + k) = before * (d.R * after[i + 1].R.col(2));
      }
      before = before * seg[i].t.R;
    }
  }
  return tip;
}

class KinematicModel : public TipModel {
 public:
  KinematicModel(const RobotConfig& robot, bool pcc) : robot_(robot), pcc_(pcc) {}
  int variableCount() const override { return 2 * robot_.segment_count; }
  VariableBounds bounds() const override { return VariableBounds::kBendingDisc; }
  Eigen::VectorXd lower() const override { return Eigen::VectorXd::Zero(variableCount()); }
  Eigen::VectorXd upper() const override {
    Eigen::VectorXd u(variableCount());
    for (int i = 0; i < robot_.segment_count; ++i)
      u[2 * i] = u[2 * i + 1] = robot_.segments[i].max_bend_rad;
    return u;
  }
  bool evaluate(const Eigen::VectorXd& x, TipState& tip, TipJacobian* jacobian) override {
    tip = chainTip(robot_, x, pcc_, jacobian);
    return true;
  }
  std::string name() const override { return pcc_ ? "pcc" : "cc"; }

 private:
  RobotConfig robot_;
  bool pcc_;
};

}  // namespace

Eigen::VectorXd bendingFromPose(const RobotConfig& robot, const Pose& pose) {
  Eigen::VectorXd x(2 * robot.segment_count);
  for (int i = 0; i < robot.segment_count; ++i) {
    x[2 * i] = pose.theta2_rad[i] * std::cos(static_cast<double>(pose.theta1_rad[i]));
    x[2 * i + 1] = pose.theta2_rad[i] * std::sin(static_cast<double>(pose.theta1_rad[i]));
  }
  return x;
}

Pose poseFromBending(const RobotConfig& robot, const Eigen::VectorXd& x, const Pose* previous) {
  Pose pose = straightPose();
  for (int i = 0; i < robot.segment_count; ++i) {
    const double bend = std::hypot(x[2 * i], x[2 * i + 1]);
    double direction = previous ? previous->theta1_rad[i] : 0.0;
    if (bend > 1e-12) direction = std::atan2(x[2 * i + 1], x[2 * i]);
    direction = std::fmod(direction, kTwoPi);
    if (direction < 0) direction += kTwoPi;
    pose.theta1_rad[i] = static_cast<float>(direction);
    pose.theta2_rad[i] = static_cast<float>(bend);
  }
  return pose;
}

std::unique_ptr<TipModel> makeConstantCurvatureModel(const RobotConfig& robot) {
  return std::make_unique<KinematicModel>(robot, false);
}

std::unique_ptr<TipModel> makePiecewiseConstantCurvatureModel(const RobotConfig& robot) {
  return std::make_unique<KinematicModel>(robot, true);
}

TipState kinematicTip(const RobotConfig& robot, const Pose& pose, bool pcc, TipJacobian* jacobian) {
  return chainTip(robot, bendingFromPose(robot, pose), pcc, jacobian);
}

}  // namespace endo::host::ik
