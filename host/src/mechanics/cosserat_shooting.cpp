// The shooting integration of the Cosserat-rod statics: the composite constitutive law (M5),
// the strain ODE (M7)-(M8) with capstan friction (M11), RK4 across the gaps, exact rigid discs,
// and the preparation of a model for one solve. Equation numbers refer to docs/mechanics.md.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <type_traits>

#include "cosserat_internal.hpp"

namespace endo::host::mechanics::detail {

namespace {

template <typename T>
using V3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using M3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using V6 = Eigen::Matrix<T, 6, 1>;
template <typename T>
using M6 = Eigen::Matrix<T, 6, 6>;
using Vec6 = V6<double>;
using Mat6 = M6<double>;

// The value part of a scalar of either pass.
inline double value(double x) { return x; }
inline double value(const Jet& x) { return x.a; }
template <typename Derived>
Eigen::Matrix<double, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime> values(
    const Eigen::MatrixBase<Derived>& m) {
  return m.unaryExpr([](const typename Derived::Scalar& x) { return value(x); });
}
// Exactly zero in value and every derivative (a slack tendon that no derivative direction
// seeds: its terms can be skipped).
inline bool isZero(double x) { return x == 0.0; }
inline bool isZero(const Jet& x) { return x.a == 0.0 && x.v.isZero(0.0); }
// Finite in value and every derivative.
inline bool finite(double x) { return std::isfinite(x); }
inline bool finite(const Jet& x) { return std::isfinite(x.a) && x.v.allFinite(); }
template <typename Derived>
bool allFinite(const Eigen::MatrixBase<Derived>& m) {
  for (int c = 0; c < m.cols(); ++c)
    for (int r = 0; r < m.rows(); ++r)
      if (!finite(m(r, c))) return false;
  return true;
}

template <typename T>
M3<T> skew(const V3<T>& a) {
  M3<T> s;
  s << T(0.0), -a.z(), a.y(), a.z(), T(0.0), -a.x(), -a.y(), a.x(), T(0.0);
  return s;
}

// Composite cross-section resultants in the body frame for given strains (M5):
// n_b = K_se (v - e3) + sum tau_i t_i,  m_b = K_bt u + sum tau_i r_i x t_i,
// with t_i = w_i / |w_i|, w_i = v + u x r_i the tendon tangent (M4). Optionally the Jacobian
// d(n_b, m_b)/d(v, u) = K + sum tau_i T_i^T P_i T_i, T_i = [I, -[r_i]x],
// P_i = (I - t_i t_i^T)/|w_i| (Rucker-Webster's A, B, G, H blocks), and every |w_i|.
template <typename T>
bool composite(const Model& model, const SegmentModel& seg, int first, const T* tau, const V3<T>& v,
               const V3<T>& u, V3<T>& nb, V3<T>& mb, M6<T>* jac, T* wnorm) {
  nb = seg.kse.cwiseProduct(v - V3<T>::UnitZ());
  mb = seg.kbt.cwiseProduct(u);
  // Jacobian sums, with alpha_i = tau_i / |w_i| and q_i = r_i x t_i:
  // P_i = alpha (I - t t^T), P_i [r]x = alpha ([r]x + t q^T), -[r]x P_i [r]x =
  // alpha (|r|^2 I - r r^T - q q^T). Accumulating them term by term avoids 3x3 products.
  T s_alpha(0.0), s_alpha_r2(0.0);
  V3<T> s_alpha_r = V3<T>::Zero();
  M3<T> s_tt = M3<T>::Zero(), s_tq = M3<T>::Zero(), s_qq = M3<T>::Zero(), s_rr = M3<T>::Zero();
  for (int i = first; i < model.tendon_count; ++i) {
    const Vec3& r = model.tendons[i].r_mm;
    const V3<T> w = v + u.cross(r.cast<T>());
    const T len = w.norm();
    if (!(len > 1e-9)) return false;  // tendon path degenerate: the model breaks down
    if (wnorm) wnorm[i] = len;
    const T& t_i = tau[i];
    if (isZero(t_i)) continue;  // slack tendon: no load, skip the work
    const V3<T> t = w / len;
    const V3<T> q = r.cast<T>().cross(t);
    nb += t_i * t;
    mb += t_i * q;
    if (jac) {
      const T alpha = t_i / len;
      s_alpha += alpha;
      s_alpha_r += alpha * r;
      s_alpha_r2 += alpha * r.squaredNorm();
      // Outer products written out: Eigen's generic product kernel is not inlined here.
      const V3<T> at = alpha * t, aq = alpha * q, ar = alpha * r;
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
    M6<T>& J = *jac;
    J.template topLeftCorner<3, 3>() = s_alpha * M3<T>::Identity() - s_tt;
    J.template topLeftCorner<3, 3>().diagonal() += seg.kse;
    J.template topRightCorner<3, 3>() = -skew<T>(s_alpha_r) - s_tq;
    J.template bottomLeftCorner<3, 3>() = J.template topRightCorner<3, 3>().transpose();
    J.template bottomRightCorner<3, 3>() = s_alpha_r2 * M3<T>::Identity() - s_rr - s_qq;
    J.template bottomRightCorner<3, 3>().diagonal() += seg.kbt;
  }
  return finite(nb.squaredNorm() + mb.squaredNorm());
}

// Solves J x = b for the symmetric composite Jacobian (positive definite for non-negative
// tensions). Block elimination with closed-form 3x3 inverses (J = [A B; B^T C], Schur complement
// S = C - B^T A^-1 B) is about twice as fast as a generic 6x6 factorisation; both pivots are
// positive definite for non-negative tensions (A ~ K_se, S ~ K_bt), checked by their
// determinants, else pivoted LU. Factored once, it solves for many right-hand sides.
class SymmetricSolver {
 public:
  explicit SymmetricSolver(const Mat6& J) : J_(J), B_(J.topRightCorner<3, 3>()) {
    const Mat3 A = J.topLeftCorner<3, 3>();
    const Mat3 C = J.bottomRightCorner<3, 3>();
    const double det_a = A.determinant();
    if (det_a > 0.0 && std::isfinite(det_a)) {
      a_inv_ = A.inverse();
      a_inv_b_ = a_inv_ * B_;
      const Mat3 schur = C - B_.transpose() * a_inv_b_;
      const double det_s = schur.determinant();
      if (det_s > 0.0 && std::isfinite(det_s)) {
        s_inv_ = schur.inverse();
        blocks_ = true;
        return;
      }
    }
    lu_ = J.partialPivLu();
  }
  Vec6 solve(const Vec6& b) const {
    if (!blocks_) return lu_.solve(b);
    const Vec3 y1 = a_inv_ * b.head<3>();
    const Vec3 x2 = s_inv_ * (b.tail<3>() - B_.transpose() * y1);
    Vec6 x;
    x << y1 - a_inv_b_ * x2, x2;
    return x;
  }
  // Many right-hand sides at once (the derivative directions of a dual-number solve).
  template <int K>
  Eigen::Matrix<double, 6, K> solve(const Eigen::Matrix<double, 6, K>& b) const {
    if (!blocks_) return lu_.solve(b);
    const Eigen::Matrix<double, 3, K> y1 = a_inv_ * b.template topRows<3>();
    const Eigen::Matrix<double, 3, K> x2 =
        s_inv_ * (b.template bottomRows<3>() - B_.transpose() * y1);
    Eigen::Matrix<double, 6, K> x;
    x.template topRows<3>() = y1 - a_inv_b_ * x2;
    x.template bottomRows<3>() = x2;
    return x;
  }

 private:
  Mat6 J_;
  Mat3 B_, a_inv_, a_inv_b_, s_inv_;
  bool blocks_ = false;
  Eigen::PartialPivLU<Mat6> lu_;
};

Vec6 solveSymmetric(const Mat6& J, const Vec6& b) { return SymmetricSolver(J).solve(b); }

// The composite Jacobian times a fixed vector x (6: dv, du), matrix-free:
// J x = K x + sum tau_i T_i^T P_i T_i x with T_i x = x_v + x_u x r_i and T_i^T z = [z; r_i x z]
// (the same blocks composite() sums). On dual numbers its derivative part is dJ x, what the
// dual-number solve of J x = b needs, without a 6x6 matrix of dual numbers.
template <typename T>
V6<T> jacobianTimes(const Model& model, const SegmentModel& seg, int first, const T* tau,
                    const V3<T>& v, const V3<T>& u, const Vec6& x) {
  const Vec3 xv = x.head<3>(), xu = x.tail<3>();
  V3<T> top = seg.kse.cwiseProduct(xv).cast<T>(), bottom = seg.kbt.cwiseProduct(xu).cast<T>();
  for (int i = first; i < model.tendon_count; ++i) {
    if (isZero(tau[i])) continue;
    const Vec3& r = model.tendons[i].r_mm;
    const V3<T> w = v + u.cross(r.cast<T>());
    const T len = w.norm();
    const V3<T> t = w / len;
    const Vec3 y = xv + xu.cross(r);
    const V3<T> py = (tau[i] / len) * (y.cast<T>() - t * t.dot(y.cast<T>()));
    top += py;
    bottom += r.cast<T>().cross(py);
  }
  V6<T> out;
  out << top, bottom;
  return out;
}

// The linear system J [v'; u'] = rhs of the strain ODE at one point, in either pass. The
// double pass factors J; the dual-number pass factors J's value only: J x = b differentiates
// to J dx = db - dJ x, so one factorisation serves the value and every derivative direction.
template <typename T>
struct StrainSystem;

template <>
struct StrainSystem<double> {
  Mat6 J;
  bool build(const Model& model, const SegmentModel& seg, int first, const double* tau,
             const Vec3& v, const Vec3& u, Vec3& nb, Vec3& mb, double* wnorm) {
    return composite(model, seg, first, tau, v, u, nb, mb, &J, wnorm);
  }
  Vec6 solve(const Vec6& b) const { return solveSymmetric(J, b); }
};

template <>
struct StrainSystem<Jet> {
  Mat6 J0;
  const Model* model = nullptr;
  const SegmentModel* seg = nullptr;
  int first = 0;
  const Jet* tau = nullptr;
  V3<Jet> v, u;
  bool build(const Model& m, const SegmentModel& s, int f, const Jet* t, const V3<Jet>& v_in,
             const V3<Jet>& u_in, V3<Jet>& nb, V3<Jet>& mb, Jet* wnorm) {
    model = &m;
    seg = &s;
    first = f;
    tau = t;
    v = v_in;
    u = u_in;
    if (!composite(m, s, f, t, v, u, nb, mb, static_cast<M6<Jet>*>(nullptr), wnorm)) return false;
    std::array<double, kMaxTotalTendons> tau0{};
    for (int i = f; i < m.tendon_count; ++i) tau0[i] = t[i].a;
    Vec3 nb0, mb0;
    return composite(m, s, f, tau0.data(), Vec3(values(v)), Vec3(values(u)), nb0, mb0, &J0,
                     static_cast<double*>(nullptr));
  }
  V6<Jet> solve(const V6<Jet>& b) const {
    const SymmetricSolver solver(J0);
    const Vec6 x0 = solver.solve(values(b));
    const V6<Jet> jx = jacobianTimes(*model, *seg, first, tau, v, u, x0);
    Eigen::Matrix<double, 6, kJetWidth> rhs;
    for (int r = 0; r < 6; ++r) rhs.row(r) = (b(r).v - jx(r).v).transpose();
    const Eigen::Matrix<double, 6, kJetWidth> dx = solver.solve(rhs);
    V6<Jet> x;
    for (int r = 0; r < 6; ++r) {
      x(r).a = x0(r);
      x(r).v = dx.row(r).transpose();
    }
    return x;
  }
};

// Strains (v, u) whose composite resultants equal (nb_target, mb_target): Newton on (M5),
// started from the v, u passed in (the previous gap's end), converged to round-off so that the
// shooting map stays smooth.
bool solveStrains(const Model& model, const SegmentModel& seg, int first, const double* tau,
                  const Vec3& nb_target, const Vec3& mb_target, Vec3& v, Vec3& u) {
  Vec3 nb, mb;
  Mat6 jac;
  double last = 0;
  for (int it = 0; it < 30; ++it) {
    if (!composite(model, seg, first, tau, v, u, nb, mb, &jac, static_cast<double*>(nullptr))) {
      return false;
    }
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

// The dual-number strains: the value by the double Newton above, then one Newton step on the
// dual numbers. At a converged value the residual's value part is zero, so that step's
// derivative part is -J^-1 d(residual)/d(inputs): the implicit function theorem, exact.
bool solveStrains(const Model& model, const SegmentModel& seg, int first, const Jet* tau,
                  const V3<Jet>& nb_target, const V3<Jet>& mb_target, V3<Jet>& v, V3<Jet>& u) {
  std::array<double, kMaxTotalTendons> tau0{};
  for (int i = first; i < model.tendon_count; ++i) tau0[i] = tau[i].a;
  Vec3 v0 = values(v), u0 = values(u);
  if (!solveStrains(model, seg, first, tau0.data(), values(nb_target), values(mb_target), v0, u0))
    return false;
  for (int k = 0; k < 3; ++k) {
    v(k) = Jet(v0(k));
    u(k) = Jet(u0(k));
  }
  // The residual's value is zero to round-off, so the step needs J's value only.
  V3<Jet> nb, mb;
  Mat6 jac;
  Vec3 nb0, mb0;
  if (!composite(model, seg, first, tau, v, u, nb, mb, static_cast<M6<Jet>*>(nullptr),
                 static_cast<Jet*>(nullptr)) ||
      !composite(model, seg, first, tau0.data(), v0, u0, nb0, mb0, &jac,
                 static_cast<double*>(nullptr))) {
    return false;
  }
  V6<Jet> res;
  res << nb - nb_target, mb - mb_target;
  const SymmetricSolver solver(jac);
  Eigen::Matrix<double, 6, kJetWidth + 1> b;
  for (int r = 0; r < 6; ++r) {
    b(r, 0) = res(r).a;
    b.block<1, kJetWidth>(r, 1) = res(r).v.transpose();
  }
  const Eigen::Matrix<double, 6, kJetWidth + 1> step = solver.solve(b);
  for (int r = 0; r < 3; ++r) {
    v(r).a -= step(r, 0);
    v(r).v = -step.block<1, kJetWidth>(r, 1).transpose();
    u(r).a -= step(3 + r, 0);
    u(r).v = -step.block<1, kJetWidth>(3 + r, 1).transpose();
  }
  return allFinite(v) && allFinite(u);
}

// 16 unit directions around the disc rim, every 22.5 degrees (for the clearance check).
const std::array<Vec3, 16> kRimDirections = [] {
  std::array<Vec3, 16> d;
  for (int k = 0; k < 16; ++k) d[k] = Vec3(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8), 0.0);
  return d;
}();

template <typename T>
struct Derivative {
  V3<T> dp, dv, du;
  M3<T> dR;
  T dphi = T(0.0);  // friction wrap (M11): mu |u_perp|
};

// |u_perp| smoothed below 1e-6 rad/mm so that the shooting map stays differentiable at the
// straight spine; 1e-6 rad/mm is 1e-4 rad over ENDO.
constexpr double kWrapSmoothing_per_mm = 1e-6;

// Tensions at wrap phi: tau_i(s) = tau_i(0) exp(-sign_i phi(s)) (capstan, M11). Without
// friction the base tensions themselves.
template <typename T>
const T* stageTensions(const Model& m, int first, const T* tau0, const T& phi,
                       std::array<T, kMaxTotalTendons>& buffer) {
  using std::exp;
  if (!m.friction || phi == 0.0) return tau0;
  for (int i = first; i < m.tendon_count; ++i) {
    buffer[i] = tau0[i] * exp(-m.friction_sign[i] * phi);
  }
  return buffer.data();
}

// Right-hand side in a gap (M6)-(M8): p' = R v, R' = R [u]x and Rucker-Webster's strain ODE
// J [v'; u'] = [-u x n_b; -u x m_b - v x n_b] (N constant in a gap: no distributed load).
template <typename T>
bool gapRhs(const Model& model, const SegmentModel& seg, int first, const T* tau, const M3<T>& R,
            const V3<T>& v, const V3<T>& u, Derivative<T>& d, T* wnorm) {
  using std::sqrt;
  V3<T> nb, mb;
  StrainSystem<T> system;
  if (!system.build(model, seg, first, tau, v, u, nb, mb, wnorm)) return false;
  V6<T> rhs;
  rhs << -u.cross(nb), -u.cross(mb) - v.cross(nb);
  d.dphi = T(0.0);
  if (model.friction && seg.friction_coefficient > 0.0) {
    // Capstan friction (M11): tau_i' = -sign_i mu |u_perp| tau_i; differentiating (M5) then
    // adds -sum tau_i' [t_i; r_i x t_i] to the right-hand side.
    const double e = kWrapSmoothing_per_mm;
    d.dphi = seg.friction_coefficient * (sqrt(u.x() * u.x() + u.y() * u.y() + e * e) - e);
    for (int i = first; i < model.tendon_count; ++i) {
      if (isZero(tau[i]) || model.friction_sign[i] == 0.0) continue;
      const V3<T> r = model.tendons[i].r_mm.cast<T>();
      const V3<T> w = v + u.cross(r);
      const V3<T> t = w / w.norm();
      const T dtau = -model.friction_sign[i] * d.dphi * tau[i];
      rhs.template head<3>() -= dtau * t;
      rhs.template tail<3>() -= dtau * r.cross(t);
    }
  }
  const V6<T> strain_rate = system.solve(rhs);
  d.dp = R * v;
  d.dR = R * skew<T>(u);
  d.dv = strain_rate.template head<3>();
  d.du = strain_rate.template tail<3>();
  return allFinite(strain_rate);
}

// Projects R back onto the rotations (RK4 drifts off them): the polar factor's first-order
// form R (3 I - R^T R) / 2, smooth, so the dual pass differentiates it like the value.
template <typename T>
void orthonormalize(M3<T>& R) {
  const M3<T> RtR = R.transpose() * R;
  R = T(0.5) * R * (T(3.0) * M3<T>::Identity() - RtR);
}

// One base-to-tip integration for a base moment M0 and tensions tau (the shooting map), in
// either scalar type: the single copy of the physics both passes run.
template <typename T>
bool shootT(const Model& model, const V3<T>& base_moment_Nmm, const T* tau0, ShotOutputT<T>& out,
            const Recorder* rec) {
  constexpr bool kRecord = std::is_same<T, double>::value;
  V3<T> p = V3<T>::Zero();
  M3<T> R = M3<T>::Identity();
  V3<T> N = model.base_force_N.cast<T>();  // composite force, piecewise constant (M3)
  V3<T> M = base_moment_Nmm;               // composite moment about p(s)
  V3<T> v = V3<T>::UnitZ();
  V3<T> u = V3<T>::Zero();
  out.length_mm.fill(T(0.0));
  out.min_clearance_mm = std::numeric_limits<double>::infinity();
  double s = 0;
  std::array<T, kMaxTotalTendons> w1{}, w2{}, w3{}, w4{};
  // Friction wrap accumulated from the base (M11) and the tensions it leaves.
  T phi(0.0);
  std::array<T, kMaxTotalTendons> tau_buf{}, tau_stage_buf{};

  auto sample = [&](int segment, const V3<T>& n_rod, const V3<T>& m_rod, const V3<T>& curv,
                    bool disc_top = false) {
    if constexpr (kRecord) {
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
    }
  };
  const bool recording = kRecord && rec && rec->samples;

  for (int j = 0; j < model.segment_count; ++j) {
    const SegmentModel& seg = model.segments[j];
    const int first = model.first_tendon[j];
    const double h = seg.gap_mm / model.steps_per_gap;
    for (int d = 0; d < seg.discs; ++d) {
      const T* tau = stageTensions(model, first, tau0, phi, tau_buf);
      // Gap start: strains from the composite resultants (M5); this is where the jumps of the
      // tendon set (terminations) and the rigid discs enter.
      const V3<T> nb_target = R.transpose() * N, mb_target = R.transpose() * M;
      if (!solveStrains(model, seg, first, tau, nb_target, mb_target, v, u)) return false;
      if (recording) {
        sample(j, R * seg.kse.cwiseProduct(v - V3<T>::UnitZ()), R * seg.kbt.cwiseProduct(u), u);
      }
      const V3<T> p_below = p;  // top face of the disc (or base plate) below this gap
      const M3<T> R_below = R;
      for (int k = 0; k < model.steps_per_gap; ++k) {
        // Classical RK4 on (p, R, v, u); the tendon lengths (M9) are quadratures of |w_i|
        // at the same stages.
        Derivative<T> k1, k2, k3, k4;
        const T* tau1 = stageTensions(model, first, tau0, phi, tau_buf);
        if (!gapRhs(model, seg, first, tau1, R, v, u, k1, w1.data())) return false;
        const T* tau2 =
            stageTensions(model, first, tau0, T(phi + 0.5 * h * k1.dphi), tau_stage_buf);
        if (!gapRhs(model, seg, first, tau2, M3<T>(R + 0.5 * h * k1.dR), V3<T>(v + 0.5 * h * k1.dv),
                    V3<T>(u + 0.5 * h * k1.du), k2, w2.data())) {
          return false;
        }
        const T* tau3 =
            stageTensions(model, first, tau0, T(phi + 0.5 * h * k2.dphi), tau_stage_buf);
        if (!gapRhs(model, seg, first, tau3, M3<T>(R + 0.5 * h * k2.dR), V3<T>(v + 0.5 * h * k2.dv),
                    V3<T>(u + 0.5 * h * k2.du), k3, w3.data())) {
          return false;
        }
        const T* tau4 = stageTensions(model, first, tau0, T(phi + h * k3.dphi), tau_stage_buf);
        if (!gapRhs(model, seg, first, tau4, M3<T>(R + h * k3.dR), V3<T>(v + h * k3.dv),
                    V3<T>(u + h * k3.du), k4, w4.data())) {
          return false;
        }
        const double h6 = h / 6.0;
        phi += h6 * (k1.dphi + 2.0 * k2.dphi + 2.0 * k3.dphi + k4.dphi);
        p += h6 * (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp);
        R += h6 * (k1.dR + 2.0 * k2.dR + 2.0 * k3.dR + k4.dR);
        v += h6 * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
        u += h6 * (k1.du + 2.0 * k2.du + 2.0 * k3.du + k4.du);
        for (int i = first; i < model.tendon_count; ++i) {
          out.length_mm[i] += h6 * (w1[i] + 2.0 * w2[i] + 2.0 * w3[i] + w4[i]);
        }
        s += h;
        if (recording && allFinite(v)) {
          sample(j, R * seg.kse.cwiseProduct(v - V3<T>::UnitZ()), R * seg.kbt.cwiseProduct(u), u);
        }
      }
      if (!(allFinite(v) && allFinite(u) && allFinite(R) && v.z() > 0.0)) return false;
      orthonormalize(R);
      // Rim clearance: axial distance between the two faces bounding the gap at 16 points of
      // the disc rim (values only). Negative means the rims overlap: contact is not modelled.
      {
        const Vec3 p1 = values(p), p0 = values(p_below);
        const Mat3 R1 = values(R), R0 = values(R_below);
        const Vec3 axis = (R0.col(2) + R1.col(2)).normalized();
        for (int k = 0; k < 16; ++k) {
          const Vec3 rim = seg.rim_radius_mm * kRimDirections[k];
          const double gap = ((p1 + R1 * rim) - (p0 + R0 * rim)).dot(axis);
          out.min_clearance_mm = std::min(out.min_clearance_mm, gap);
        }
      }
      // Composite moment at the gap's end (bottom face of the disc).
      tau = stageTensions(model, first, tau0, phi, tau_buf);
      V3<T> nb, mb;
      if (!composite(model, seg, first, tau, v, u, nb, mb, static_cast<M6<T>*>(nullptr),
                     static_cast<T*>(nullptr))) {
        return false;
      }
      M = R * mb;
      // Rigid disc: p' = R e3, R' = 0, M' = -p' x N, weight at the disc centre (M3).
      const V3<T> half = 0.5 * seg.disc_mm * R.col(2);
      M -= half.cross(N);
      N -= seg.disc_weight_N.cast<T>();
      M -= half.cross(N);
      p += 2.0 * half;
      s += seg.disc_mm;
      for (int i = first; i < model.tendon_count; ++i) out.length_mm[i] += seg.disc_mm;
      if constexpr (kRecord) {
        if (recording) {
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
    }
    if constexpr (kRecord) {
      if (rec && rec->frames) {
        Frame f = Frame::Identity();
        f.linear() = R;
        f.translation() = p;
        rec->frames->segment_ends.push_back(f);
      }
    }
  }
  // Tip boundary condition: composite moment equals the applied tip moment (M2).
  out.tip_moment_residual_Nmm = M - model.tip_moment_Nmm.cast<T>();
  out.tip_rotation = R;
  out.tip_position_mm = p;
  return allFinite(out.tip_moment_residual_Nmm);
}

}  // namespace

bool shoot(const Model& model, const Vec3& base_moment_Nmm, const double* tau0, ShotOutput& out,
           const Recorder* rec) {
  if (!shootT<double>(model, base_moment_Nmm, tau0, out, rec)) return false;
  out.tip.linear() = out.tip_rotation;
  out.tip.translation() = out.tip_position_mm;
  return true;
}

bool shootJet(const Model& model, const Eigen::Matrix<Jet, 3, 1>& base_moment_Nmm, const Jet* tau,
              ShotOutputT<Jet>& out) {
  return shootT<Jet>(model, base_moment_Nmm, tau, out, nullptr);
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
