// The shooting integration of the Cosserat-rod statics: the composite constitutive law (M5),
// the strain ODE (M7)-(M8) with capstan friction (M11), RK4 across the gaps, exact rigid discs,
// and the preparation of a model for one solve. Equation numbers refer to docs/mechanics.md.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "cosserat_internal.hpp"

namespace endo::host::mechanics::detail {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

Mat3 skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

// Composite cross-section resultants in the body frame for given strains (M5):
// n_b = K_se (v - e3) + sum tau_i t_i,  m_b = K_bt u + sum tau_i r_i x t_i,
// with t_i = w_i / |w_i|, w_i = v + u x r_i the tendon tangent (M4). Optionally the Jacobian
// d(n_b, m_b)/d(v, u) = K + sum tau_i T_i^T P_i T_i, T_i = [I, -[r_i]x],
// P_i = (I - t_i t_i^T)/|w_i| (Rucker-Webster's A, B, G, H blocks), and every |w_i|.
bool composite(const Model& model, const SegmentModel& seg, int first, const double* tau,
               const Vec3& v, const Vec3& u, Vec3& nb, Vec3& mb, Mat6* jac, double* wnorm) {
  nb = seg.kse.cwiseProduct(v - Vec3::UnitZ());
  mb = seg.kbt.cwiseProduct(u);
  // Jacobian sums, with alpha_i = tau_i / |w_i| and q_i = r_i x t_i:
  // P_i = alpha (I - t t^T), P_i [r]x = alpha ([r]x + t q^T), -[r]x P_i [r]x =
  // alpha (|r|^2 I - r r^T - q q^T). Accumulating them term by term avoids 3x3 products.
  double s_alpha = 0, s_alpha_r2 = 0;
  Vec3 s_alpha_r = Vec3::Zero();
  Mat3 s_tt = Mat3::Zero(), s_tq = Mat3::Zero(), s_qq = Mat3::Zero(), s_rr = Mat3::Zero();
  for (int i = first; i < model.tendon_count; ++i) {
    const Vec3& r = model.tendons[i].r_mm;
    const Vec3 w = v + u.cross(r);
    const double len = w.norm();
    if (!(len > 1e-9)) return false;  // tendon path degenerate: the model breaks down
    if (wnorm) wnorm[i] = len;
    const double t_i = tau[i];
    if (t_i == 0.0) continue;  // slack tendon: no load, skip the work
    const Vec3 t = w / len;
    const Vec3 q = r.cross(t);
    nb += t_i * t;
    mb += t_i * q;
    if (jac) {
      const double alpha = t_i / len;
      s_alpha += alpha;
      s_alpha_r += alpha * r;
      s_alpha_r2 += alpha * r.squaredNorm();
      // Outer products written out: Eigen's generic product kernel is not inlined here.
      const Vec3 at = alpha * t, aq = alpha * q, ar = alpha * r;
      for (int c = 0; c < 3; ++c) {
        for (int row = 0; row < 3; ++row) {
          s_tt(row, c) += at(row) * t(c);
          s_tq(row, c) += at(row) * q(c);
          s_qq(row, c) += aq(row) * q(c);
          s_rr(row, c) += ar(row) * r(c);
        }
      }
    }
  }
  if (jac) {
    Mat6& J = *jac;
    J.topLeftCorner<3, 3>() = s_alpha * Mat3::Identity() - s_tt;
    J.topLeftCorner<3, 3>().diagonal() += seg.kse;
    J.topRightCorner<3, 3>() = -skew(s_alpha_r) - s_tq;
    J.bottomLeftCorner<3, 3>() = J.topRightCorner<3, 3>().transpose();
    J.bottomRightCorner<3, 3>() = s_alpha_r2 * Mat3::Identity() - s_rr - s_qq;
    J.bottomRightCorner<3, 3>().diagonal() += seg.kbt;
  }
  return std::isfinite(nb.squaredNorm() + mb.squaredNorm());
}

// Solves J x = b for the symmetric composite Jacobian (positive definite for non-negative
// tensions). Block elimination with closed-form 3x3 inverses (J = [A B; B^T C], Schur complement
// S = C - B^T A^-1 B) is about twice as fast as a generic 6x6 factorisation; both pivots are
// positive definite for non-negative tensions (A ~ K_se, S ~ K_bt), checked by their
// determinants, else pivoted LU.
Vec6 solveSymmetric(const Mat6& J, const Vec6& b) {
  const Mat3 A = J.topLeftCorner<3, 3>();
  const Mat3 B = J.topRightCorner<3, 3>();
  const Mat3 C = J.bottomRightCorner<3, 3>();
  const double det_a = A.determinant();
  if (det_a > 0.0 && std::isfinite(det_a)) {
    const Mat3 a_inv = A.inverse();
    const Mat3 a_inv_b = a_inv * B;
    const Mat3 schur = C - B.transpose() * a_inv_b;
    const double det_s = schur.determinant();
    if (det_s > 0.0 && std::isfinite(det_s)) {
      const Vec3 y1 = a_inv * b.head<3>();
      const Vec3 x2 = schur.inverse() * (b.tail<3>() - B.transpose() * y1);
      Vec6 x;
      x << y1 - a_inv_b * x2, x2;
      return x;
    }
  }
  return J.partialPivLu().solve(b);
}

// Strains (v, u) whose composite resultants equal (nb_target, mb_target): Newton on (M5),
// started from the v, u passed in (the previous gap's end), converged to round-off so that the
// shooting map stays smooth enough for finite differences.
bool solveStrains(const Model& model, const SegmentModel& seg, int first, const double* tau,
                  const Vec3& nb_target, const Vec3& mb_target, Vec3& v, Vec3& u) {
  Vec3 nb, mb;
  Mat6 jac;
  double last = 0;
  for (int it = 0; it < 30; ++it) {
    if (!composite(model, seg, first, tau, v, u, nb, mb, &jac, nullptr)) return false;
    Vec6 res;
    res << nb - nb_target, mb - mb_target;
    const Vec6 step = solveSymmetric(jac, res);
    if (!std::isfinite(step.squaredNorm())) return false;
    v -= step.head<3>();
    u -= step.tail<3>();
    last = step.head<3>().cwiseAbs().maxCoeff() + step.tail<3>().cwiseAbs().maxCoeff() * seg.gap_mm;
    if (last < 1e-15) return v.z() > 0.0;
  }
  // Round-off can keep the last step just above 1e-15; anything this small is converged.
  return last < 1e-11 && v.z() > 0.0;
}

// 16 unit directions around the disc rim, every 22.5 degrees (for the clearance check).
const std::array<Vec3, 16> kRimDirections = [] {
  std::array<Vec3, 16> d;
  for (int k = 0; k < 16; ++k) d[k] = Vec3(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8), 0.0);
  return d;
}();

struct Derivative {
  Vec3 dp, dv, du;
  Mat3 dR;
  double dphi = 0;  // friction wrap (M11): mu |u_perp|
};

// |u_perp| smoothed below 1e-6 rad/mm so that the shooting map stays differentiable at the
// straight spine (the finite-difference Jacobian needs it); 1e-6 rad/mm is 1e-4 rad over ENDO.
constexpr double kWrapSmoothing_per_mm = 1e-6;

// Tensions at wrap phi: tau_i(s) = tau_i(0) exp(-sign_i phi(s)) (capstan, M11). Without
// friction the base tensions themselves.
const double* stageTensions(const Model& m, int first, const double* tau0, double phi,
                            std::array<double, kMaxTotalTendons>& buffer) {
  if (!m.friction || phi == 0.0) return tau0;
  for (int i = first; i < m.tendon_count; ++i) {
    buffer[i] = tau0[i] * std::exp(-m.friction_sign[i] * phi);
  }
  return buffer.data();
}

// Right-hand side in a gap (M6)-(M8): p' = R v, R' = R [u]x and Rucker-Webster's strain ODE
// J [v'; u'] = [-u x n_b; -u x m_b - v x n_b] (N constant in a gap: no distributed load).
bool gapRhs(const Model& model, const SegmentModel& seg, int first, const double* tau,
            const Mat3& R, const Vec3& v, const Vec3& u, Derivative& d, double* wnorm) {
  Vec3 nb, mb;
  Mat6 jac;
  if (!composite(model, seg, first, tau, v, u, nb, mb, &jac, wnorm)) return false;
  Vec6 rhs;
  rhs << -u.cross(nb), -u.cross(mb) - v.cross(nb);
  d.dphi = 0.0;
  if (model.friction && seg.friction_coefficient > 0.0) {
    // Capstan friction (M11): tau_i' = -sign_i mu |u_perp| tau_i; differentiating (M5) then
    // adds -sum tau_i' [t_i; r_i x t_i] to the right-hand side.
    const double e = kWrapSmoothing_per_mm;
    d.dphi = seg.friction_coefficient * (std::sqrt(u.x() * u.x() + u.y() * u.y() + e * e) - e);
    for (int i = first; i < model.tendon_count; ++i) {
      if (tau[i] == 0.0 || model.friction_sign[i] == 0.0) continue;
      const Vec3& r = model.tendons[i].r_mm;
      const Vec3 w = v + u.cross(r);
      const Vec3 t = w / w.norm();
      const double dtau = -model.friction_sign[i] * d.dphi * tau[i];
      rhs.head<3>() -= dtau * t;
      rhs.tail<3>() -= dtau * r.cross(t);
    }
  }
  const Vec6 strain_rate = solveSymmetric(jac, rhs);
  d.dp = R * v;
  d.dR = R * skew(u);
  d.dv = strain_rate.head<3>();
  d.du = strain_rate.tail<3>();
  return std::isfinite(strain_rate.squaredNorm());
}

void orthonormalize(Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  R = q.toRotationMatrix();
}

// One base-to-tip integration for a base moment M0 and tensions tau (the shooting map).
}  // namespace

bool shoot(const Model& model, const Vec3& base_moment_Nmm, const double* tau0, ShotOutput& out,
           const Recorder* rec) {
  Vec3 p = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  Vec3 N = model.base_force_N;  // composite force, piecewise constant (M3)
  Vec3 M = base_moment_Nmm;     // composite moment about p(s)
  Vec3 v = Vec3::UnitZ();
  Vec3 u = Vec3::Zero();
  out.length_mm.fill(0.0);
  out.min_clearance_mm = std::numeric_limits<double>::infinity();
  double s = 0;
  std::array<double, kMaxTotalTendons> w1{}, w2{}, w3{}, w4{};
  // Friction wrap accumulated from the base (M11) and the tensions it leaves.
  double phi = 0;
  std::array<double, kMaxTotalTendons> tau_buf{}, tau_stage_buf{};

  auto sample = [&](int segment, const Vec3& n_rod, const Vec3& m_rod, const Vec3& curv,
                    bool disc_top = false) {
    if (!rec || !rec->samples) return;
    BackboneSample b;
    b.disc_top = disc_top;
    b.s_mm = s;
    b.segment = segment;
    b.position_mm = p;
    b.rotation = R;
    b.force_N = n_rod;
    b.moment_Nmm = m_rod;
    b.curvature_per_mm = curv;
    rec->samples->push_back(b);
  };

  for (int j = 0; j < model.segment_count; ++j) {
    const SegmentModel& seg = model.segments[j];
    const int first = model.first_tendon[j];
    const double h = seg.gap_mm / model.steps_per_gap;
    for (int d = 0; d < seg.discs; ++d) {
      const double* tau = stageTensions(model, first, tau0, phi, tau_buf);
      // Gap start: strains from the composite resultants (M5); this is where the jumps of the
      // tendon set (terminations) and the rigid discs enter.
      if (!solveStrains(model, seg, first, tau, R.transpose() * N, R.transpose() * M, v, u)) {
        return false;
      }
      sample(j, R * seg.kse.cwiseProduct(v - Vec3::UnitZ()), R * seg.kbt.cwiseProduct(u), u);
      const Vec3 p_below = p;  // top face of the disc (or base plate) below this gap
      const Mat3 R_below = R;
      for (int k = 0; k < model.steps_per_gap; ++k) {
        // Classical RK4 on (p, R, v, u); the tendon lengths (M9) are quadratures of |w_i|
        // at the same stages.
        Derivative k1, k2, k3, k4;
        const double* tau1 = stageTensions(model, first, tau0, phi, tau_buf);
        if (!gapRhs(model, seg, first, tau1, R, v, u, k1, w1.data())) return false;
        const double* tau2 =
            stageTensions(model, first, tau0, phi + 0.5 * h * k1.dphi, tau_stage_buf);
        if (!gapRhs(model, seg, first, tau2, R + 0.5 * h * k1.dR, v + 0.5 * h * k1.dv,
                    u + 0.5 * h * k1.du, k2, w2.data())) {
          return false;
        }
        const double* tau3 =
            stageTensions(model, first, tau0, phi + 0.5 * h * k2.dphi, tau_stage_buf);
        if (!gapRhs(model, seg, first, tau3, R + 0.5 * h * k2.dR, v + 0.5 * h * k2.dv,
                    u + 0.5 * h * k2.du, k3, w3.data())) {
          return false;
        }
        const double* tau4 = stageTensions(model, first, tau0, phi + h * k3.dphi, tau_stage_buf);
        if (!gapRhs(model, seg, first, tau4, R + h * k3.dR, v + h * k3.dv, u + h * k3.du, k4,
                    w4.data())) {
          return false;
        }
        phi += h / 6.0 * (k1.dphi + 2.0 * k2.dphi + 2.0 * k3.dphi + k4.dphi);
        p += h / 6.0 * (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp);
        R += h / 6.0 * (k1.dR + 2.0 * k2.dR + 2.0 * k3.dR + k4.dR);
        v += h / 6.0 * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
        u += h / 6.0 * (k1.du + 2.0 * k2.du + 2.0 * k3.du + k4.du);
        for (int i = first; i < model.tendon_count; ++i) {
          out.length_mm[i] += h / 6.0 * (w1[i] + 2.0 * w2[i] + 2.0 * w3[i] + w4[i]);
        }
        s += h;
        if (rec && rec->samples && v.allFinite()) {
          sample(j, R * seg.kse.cwiseProduct(v - Vec3::UnitZ()), R * seg.kbt.cwiseProduct(u), u);
        }
      }
      if (!(v.allFinite() && u.allFinite() && R.allFinite() && v.z() > 0.0)) return false;
      orthonormalize(R);
      // Rim clearance: axial distance between the two faces bounding the gap at 16 points of
      // the disc rim. Negative means the rims overlap: disc contact is not modelled.
      const Vec3 axis = (R_below.col(2) + R.col(2)).normalized();
      for (int k = 0; k < 16; ++k) {
        const Vec3 rim = seg.rim_radius_mm * kRimDirections[k];
        const double gap = ((p + R * rim) - (p_below + R_below * rim)).dot(axis);
        out.min_clearance_mm = std::min(out.min_clearance_mm, gap);
      }
      // Composite moment at the gap's end (bottom face of the disc).
      tau = stageTensions(model, first, tau0, phi, tau_buf);
      Vec3 nb, mb;
      if (!composite(model, seg, first, tau, v, u, nb, mb, nullptr, nullptr)) return false;
      M = R * mb;
      // Rigid disc: p' = R e3, R' = 0, M' = -p' x N, weight at the disc centre (M3).
      const Vec3 half = 0.5 * seg.disc_mm * R.col(2);
      M -= half.cross(N);
      N -= seg.disc_weight_N;
      M -= half.cross(N);
      p += 2.0 * half;
      s += seg.disc_mm;
      for (int i = first; i < model.tendon_count; ++i) out.length_mm[i] += seg.disc_mm;
      if (rec && rec->samples) {
        // Inside a disc the tendons run parallel to its axis: the disc carries the rest.
        Vec3 n_rod = N;
        Vec3 m_rod = M;
        for (int i = first; i < model.tendon_count; ++i) {
          n_rod -= tau[i] * R.col(2);
          m_rod -= (R * model.tendons[i].r_mm).cross(tau[i] * R.col(2));
        }
        sample(j, n_rod, m_rod, Vec3::Zero(), true);
      }
      if (rec && rec->frames) {
        Frame f = Frame::Identity();
        f.linear() = R;
        f.translation() = p;
        rec->frames->discs.push_back(f);
        rec->frames->segment_of_disc.push_back(j);
      }
    }
    if (rec && rec->frames) {
      Frame f = Frame::Identity();
      f.linear() = R;
      f.translation() = p;
      rec->frames->segment_ends.push_back(f);
    }
  }
  // Tip boundary condition: composite moment equals the applied tip moment (M2).
  out.tip_moment_residual_Nmm = M - model.tip_moment_Nmm;
  out.tip.linear() = R;
  out.tip.translation() = p;
  return out.tip_moment_residual_Nmm.allFinite();
}

Model prepareModel(const CosseratModel& params, const CosseratOptions& options) {
  Model m;
  m.segment_count = params.segment_count;
  m.tendon_count = params.tendon_count;
  m.tendons = params.tendons;
  m.first_tendon = params.first_tendon;
  m.steps_per_gap = options.steps_per_gap;
  // Loads arrive in the world frame; the model lives in the base frame, which the robot file's
  // gravity direction may mount differently from the upright default.
  const Mat3 base_R_world = options.base_rotation.transpose();
  const Vec3 gravity_base = params.mounting * (base_R_world * options.gravity_mps2);
  m.tip_force_N = base_R_world * options.tip_force_N;
  m.tip_moment_Nmm = base_R_world * options.tip_moment_Nmm;
  m.base_force_N = m.tip_force_N;
  double length = 0;
  double min_ei = 1e300;
  bool any_friction = false;
  for (int j = 0; j < m.segment_count; ++j) {
    SegmentModel& seg = m.segments[j];
    static_cast<CosseratSegment&>(seg) = params.segments[j];
    seg.disc_weight_N = seg.disc_mass_g * 1e-3 * gravity_base;  // g -> kg, N
    m.base_force_N += seg.discs * seg.disc_weight_N;
    length += seg.discs * (seg.gap_mm + seg.disc_mm);
    min_ei = std::min(min_ei, seg.kbt.x());
    any_friction = any_friction || seg.friction_coefficient > 0.0;
  }
  m.total_length_mm = length;
  m.moment_scale_Nmm = min_ei / length;
  for (int i = 0; i < m.tendon_count; ++i) {
    const CosseratTendon& t = m.tendons[i];
    const double sign = options.tendon_motion_sign(t.segment, t.index);
    m.friction_sign[i] = sign > 0.0 ? 1.0 : (sign < 0.0 ? -1.0 : 0.0);
    m.friction = m.friction || (any_friction && m.friction_sign[i] != 0.0);
  }
  return m;
}

// Composite base moment of the straight spine under the external loads (M3 with p = s e3):
// the cold-start guess.
Vec3 straightBaseMoment(const Model& m) {
  Vec3 moment = m.tip_moment_Nmm + (m.total_length_mm * Vec3::UnitZ()).cross(m.tip_force_N);
  double s = 0;
  for (int j = 0; j < m.segment_count; ++j) {
    const SegmentModel& seg = m.segments[j];
    for (int d = 0; d < seg.discs; ++d) {
      s += seg.gap_mm;
      moment += ((s + 0.5 * seg.disc_mm) * Vec3::UnitZ()).cross(seg.disc_weight_N);
      s += seg.disc_mm;
    }
  }
  return moment;
}

}  // namespace endo::host::mechanics::detail
