// Constant curvature from tendon displacements (see cc_inverse.hpp for the formulation).
#include "endo/host/mechanics/cc_inverse.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <array>
#include <cmath>
#include <limits>

#include "endo/core/mapping.h"
#include "endo/host/mechanics/corrections.hpp"

namespace endo::host::mechanics {

namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

// One constraint a . X >= h of a segment's own bend X = C_i - C_{i-1}.
struct Constraint {
  Vec2 a = Vec2::Zero();  // r_k d_k, mm per rad
  double h = 0;           // effective pull minus what the proximal bend already gives, mm
};

// Feasibility tolerance, mm: the robot's tendon angles are floats (~1e-7 rad), so opposite
// holes are antiparallel only to ~1e-7 and a pull of tens of mm is consistent only to ~1e-5
// mm; this is still far below a servo tick (~46 um on ENDO's smallest pulley).
constexpr double kTol_mm = 1e-5;

bool feasible(const std::array<Constraint, kMaxTendons>& c, int n, const Vec2& x) {
  for (int k = 0; k < n; ++k) {
    if (c[k].a.dot(x) < c[k].h - kTol_mm) return false;
  }
  return true;
}

// Least bend X satisfying every constraint, or false when the polygon is empty. The minimum
// of |X|^2 over a convex polygon lies at the origin, at the foot of the perpendicular onto one
// edge line, or at a vertex: try them all (n <= 8: at most 37 candidates).
bool leastBend(const std::array<Constraint, kMaxTendons>& c, int n, Vec2& best) {
  double best_norm = std::numeric_limits<double>::infinity();
  auto consider = [&](const Vec2& x) {
    if (x.allFinite() && x.squaredNorm() < best_norm && feasible(c, n, x)) {
      best = x;
      best_norm = x.squaredNorm();
    }
  };
  consider(Vec2::Zero());
  for (int k = 0; k < n; ++k) {
    const double a2 = c[k].a.squaredNorm();
    if (a2 > 0.0) consider(c[k].h / a2 * c[k].a);
    for (int l = k + 1; l < n; ++l) {
      Mat2 A;
      A << c[k].a.transpose(), c[l].a.transpose();
      const double det = A.determinant();
      // Lines within 1e-6 rad of parallel (opposite float holes) have no useful vertex.
      if (std::abs(det) > 1e-6 * c[k].a.norm() * c[l].a.norm()) {
        consider(A.inverse() * Vec2(c[k].h, c[l].h));
      }
    }
  }
  return std::isfinite(best_norm);
}

// Infeasible pulls: minimise sum over violated constraints of (h - a . X)^2, a convex
// piecewise quadratic, by the active-set Newton iteration (exact on each piece; it stops when
// the violated set repeats). Each step is the least-norm increment, so a direction the active
// tendons do not determine (one tendon, or an opposite pair) keeps its previous value instead
// of being reset to zero: this matters for the core's mapping, whose micrometre rounding makes
// opposite pulls inconsistent by ~1 um.
Vec2 leastSquaresBend(const std::array<Constraint, kMaxTendons>& c, int n) {
  Vec2 x = Vec2::Zero();
  unsigned active = 0;
  for (int k = 0; k < n; ++k) active |= 1u << k;
  for (int it = 0; it < 32; ++it) {
    Mat2 normal = Mat2::Zero();
    Vec2 rhs = Vec2::Zero();
    for (int k = 0; k < n; ++k) {
      if (!(active & (1u << k))) continue;
      normal += c[k].a * c[k].a.transpose();
      rhs += (c[k].h - c[k].a.dot(x)) * c[k].a;
    }
    // The threshold treats opposite float holes (antiparallel to ~1e-7) as parallel.
    Eigen::CompleteOrthogonalDecomposition<Mat2> cod;
    cod.setThreshold(1e-9);
    cod.compute(normal);
    x += cod.solve(rhs);
    unsigned next = 0;
    for (int k = 0; k < n; ++k) {
      if (c[k].a.dot(x) < c[k].h - kTol_mm) next |= 1u << k;
    }
    if (next == active || next == 0) break;
    active = next;
  }
  return x;
}

}  // namespace

CcInverse ccPoseFromDisplacements(const RobotDescription& desc,
                                  const TendonValues& displacements_mm) {
  CcInverse out;
  Vec2 previous = Vec2::Zero();  // C_{i-1}: cumulative bend of the proximal segments
  for (int i = 0; i < desc.core.segment_count; ++i) {
    const int n = desc.core.segments[i].tendon_count;
    std::array<Constraint, kMaxTendons> c{};
    for (int k = 0; k < n; ++k) {
      const double beta = correctedTendonAngle_rad(desc, i, k);
      const double r = correctedTendonOffset_mm(desc, i, k);
      c[k].a = r * Vec2(std::cos(beta), std::sin(beta));
      const double q = displacements_mm(i, k) + tendonCorrection(desc, i, k).zero_offset_mm;
      c[k].h = q - c[k].a.dot(previous);
    }
    Vec2 bend;
    if (!leastBend(c, n, bend)) bend = leastSquaresBend(c, n);
    const Vec2 cumulative = previous + bend;
    for (int k = 0; k < n; ++k) {
      const double slack = c[k].a.dot(bend) - c[k].h;
      out.slack_mm(i, k) = std::max(0.0, slack);
      out.residual_mm = std::max(out.residual_mm, -slack);
    }
    const double theta2 = bend.norm();
    out.pose.theta2_rad[i] = static_cast<float>(theta2);
    out.pose.theta1_rad[i] =
        theta2 > 0.0 ? wrapAngle_rad(static_cast<float>(std::atan2(bend.y(), bend.x()))) : 0.0f;
    previous = cumulative;
  }
  return out;
}

}  // namespace endo::host::mechanics
