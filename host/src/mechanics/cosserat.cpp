// The Newton / complementarity solve of the Cosserat-rod statics, for both drives (tensions,
// displacements), on the shooting map of cosserat_shooting.cpp. See cosserat.hpp and
// docs/mechanics.md; equation numbers (M1)...(M11) refer to docs/mechanics.md.
#include "endo/host/mechanics/cosserat.hpp"

#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <vector>

#include "cosserat_internal.hpp"

namespace endo::host::mechanics {

namespace {

using detail::Model;
using detail::Recorder;
using detail::ShotOutput;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// printf-style formatting into a std::string (messages only, never on the hot path).
template <typename... Args>
std::string fmt(const char* format, Args... args) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, format, args...);
  return buffer;
}

std::string validateOptions(const CosseratOptions& o) {
  if (!o.gravity_mps2.allFinite()) return "gravity_mps2: not finite";
  if (!o.tip_force_N.allFinite()) return "tip_force_N: not finite";
  if (!o.tip_moment_Nmm.allFinite()) return "tip_moment_Nmm: not finite";
  if (!o.base_rotation.allFinite() ||
      !(o.base_rotation.transpose() * o.base_rotation).isApprox(Mat3::Identity(), 1e-9) ||
      o.base_rotation.determinant() < 0.0) {
    return "base_rotation: not a rotation matrix";
  }
  if (o.steps_per_gap < 1) return "steps_per_gap: must be >= 1";
  if (o.max_iterations < 1) return "max_iterations: must be >= 1";
  if (!(o.moment_tolerance_Nmm > 0.0)) return "moment_tolerance_Nmm: must be > 0";
  if (!(o.length_tolerance_mm > 0.0)) return "length_tolerance_mm: must be > 0";
  return "";
}

// The nonlinear system the Newton loop drives to zero, built on the smooth shooting map
// F(x) = [tip moment residual (3); tendon path lengths (displacement drive only)].
struct Problem {
  const Model* model = nullptr;
  bool displacement = false;
  std::array<double, kMaxTotalTendons> tau_fixed{};      // tension drive
  std::array<double, kMaxTotalTendons> cmd_length_mm{};  // displacement drive: rest - pull
  double tip_scale = 1;  // N mm -> mm-equivalent in the merit function
  int unknowns() const { return 3 + (displacement ? model->tendon_count : 0); }
};

bool evalF(const Problem& pb, const Eigen::VectorXd& x, Eigen::VectorXd& F, ShotOutput& shot,
           int& integrations) {
  const Model& m = *pb.model;
  std::array<double, kMaxTotalTendons> tau = pb.tau_fixed;
  if (pb.displacement) {
    for (int i = 0; i < m.tendon_count; ++i) tau[i] = x(3 + i);
  }
  ++integrations;
  if (!detail::shoot(m, x.head<3>(), tau.data(), shot, nullptr)) return false;
  F.resize(pb.unknowns());
  F.head<3>() = shot.tip_moment_residual_Nmm;
  if (pb.displacement) {
    // The tendon length the path uses up: the path minus the tendon's own stretch under its
    // tension at the servo (M10).
    for (int i = 0; i < m.tendon_count; ++i) {
      F(3 + i) = shot.length_mm[i] - m.tendons[i].stretch_mm_per_N * tau[i];
    }
  }
  return true;
}

// Fischer-Burmeister phi(a, b) = a + b - sqrt(a^2 + b^2): zero iff a >= 0, b >= 0, a b = 0.
double fischer(double a, double b) { return a + b - std::hypot(a, b); }

// H(x) from F(x): scaled tip rows, then phi(tau_i c_i, slack_i) for every tendon (M10).
Eigen::VectorXd systemResidual(const Problem& pb, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& F) {
  Eigen::VectorXd H(pb.unknowns());
  H.head<3>() = pb.tip_scale * F.head<3>();
  if (pb.displacement) {
    const Model& m = *pb.model;
    for (int i = 0; i < m.tendon_count; ++i) {
      const double a = x(3 + i) * m.tendons[i].compliance_mm_per_N;
      const double b = pb.cmd_length_mm[i] - F(3 + i);
      H(3 + i) = fischer(a, b);
    }
  }
  return H;
}

// An element of the generalized (Clarke) Jacobian of H, from the Jacobian of F.
Eigen::MatrixXd systemJacobian(const Problem& pb, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& F, const Eigen::MatrixXd& JF) {
  const int n = pb.unknowns();
  Eigen::MatrixXd JH(n, n);
  JH.topRows<3>() = pb.tip_scale * JF.topRows<3>();
  if (pb.displacement) {
    const Model& m = *pb.model;
    for (int i = 0; i < m.tendon_count; ++i) {
      const double c = m.tendons[i].compliance_mm_per_N;
      const double a = x(3 + i) * c;
      const double b = pb.cmd_length_mm[i] - F(3 + i);
      const double rho = std::hypot(a, b);
      // At the kink a = b = 0 any element of the generalized gradient works; this one keeps
      // both partial derivatives positive so the Newton matrix stays regular.
      const double da = rho > 1e-14 ? 1.0 - a / rho : 1.0 - M_SQRT1_2;
      const double db = rho > 1e-14 ? 1.0 - b / rho : 1.0 - M_SQRT1_2;
      JH.row(3 + i) = -db * JF.row(3 + i);
      JH(3 + i, 3 + i) += da * c;
    }
  }
  return JH;
}

// True when tendon i is slack with no tension: its Fischer-Burmeister row is then exactly
// c_i dtau_i = 0 (phi(0, b > 0) = 0, dphi/db = 0), so Newton keeps tau_i = 0 and the Jacobian
// column of tau_i never enters the step. Skipping those columns is what makes the
// displacement drive affordable: about half the tendons are slack in a typical pose.
bool slackColumn(const Problem& pb, const Eigen::VectorXd& x, const Eigen::VectorXd& F, int i) {
  return pb.displacement && x(3 + i) == 0.0 && pb.cmd_length_mm[i] - F(3 + i) > 1e-6;
}

// The exact Jacobian of the shooting map, columns `cols` (indices into the unknowns), by
// forward-mode dual numbers through the same integration (detail::shootJet), kJetWidth columns
// a pass. With `tip` also the derivatives of the tip position and axis (6 rows), same columns.
// Other columns of JF are left as they are.
bool jetColumns(const Problem& pb, const Eigen::VectorXd& x, const std::vector<int>& cols,
                Eigen::MatrixXd& JF, Eigen::Matrix<double, 6, Eigen::Dynamic>* tip,
                int& integrations) {
  using detail::Jet;
  const Model& m = *pb.model;
  const int n = pb.unknowns();
  if (JF.rows() != n || JF.cols() != n) JF = Eigen::MatrixXd::Zero(n, n);
  if (tip) tip->setZero(6, n);
  std::array<Jet, kMaxTotalTendons> tau{};
  detail::ShotOutputT<Jet> shot;
  for (size_t begin = 0; begin < cols.size(); begin += detail::kJetWidth) {
    const size_t end = std::min(cols.size(), begin + detail::kJetWidth);
    Eigen::Matrix<Jet, 3, 1> moment;
    for (int k = 0; k < 3; ++k) moment(k) = Jet(x(k));
    for (int i = 0; i < m.tendon_count; ++i)
      tau[i] = Jet(pb.displacement ? x(3 + i) : pb.tau_fixed[i]);
    for (size_t c = begin; c < end; ++c) {
      const int j = cols[c];
      const int slot = static_cast<int>(c - begin);
      if (j < 3) {
        moment(j).v(slot) = 1.0;
      } else {
        tau[j - 3].v(slot) = 1.0;
      }
    }
    ++integrations;
    if (!detail::shootJet(m, moment, tau.data(), shot)) return false;
    for (size_t c = begin; c < end; ++c) {
      const int j = cols[c];
      const int slot = static_cast<int>(c - begin);
      for (int k = 0; k < 3; ++k) JF(k, j) = shot.tip_moment_residual_Nmm(k).v(slot);
      if (pb.displacement) {
        for (int i = 0; i < m.tendon_count; ++i) {
          JF(3 + i, j) =
              shot.length_mm[i].v(slot) - (j == 3 + i ? m.tendons[i].stretch_mm_per_N : 0.0);
        }
      }
      if (tip) {
        for (int k = 0; k < 3; ++k) {
          (*tip)(k, j) = shot.tip_position_mm(k).v(slot);
          (*tip)(3 + k, j) = shot.tip_rotation(k, 2).v(slot);
        }
      }
    }
  }
  return JF.allFinite();
}

// The Newton matrix's columns: all of them but those of slack tendons (their rows pin them).
bool exactJacobian(const Problem& pb, const Eigen::VectorXd& x, const Eigen::VectorXd& F,
                   Eigen::MatrixXd& JF, int& integrations) {
  std::vector<int> cols;
  cols.reserve(pb.unknowns());
  for (int j = 0; j < pb.unknowns(); ++j)
    if (j < 3 || !slackColumn(pb, x, F, j - 3)) cols.push_back(j);
  return jetColumns(pb, x, cols, JF, nullptr, integrations);
}

struct NewtonOutcome {
  SolveStatus status = SolveStatus::kNotConverged;
  std::string message;
  Eigen::VectorXd x;
  Eigen::MatrixXd JF;
  ShotOutput shot;
  double residual = 0;
  int iterations = 0;
  int integrations = 0;
  int jacobians = 0;
};

double convergenceResidual(const Problem& pb, const Eigen::VectorXd& H, double moment_tol,
                           double length_tol, bool* converged) {
  const double tip = H.head<3>().cwiseAbs().maxCoeff() / pb.tip_scale;
  const double fb = pb.displacement ? H.tail(H.size() - 3).cwiseAbs().maxCoeff() : 0.0;
  *converged = tip <= moment_tol && fb <= length_tol;
  return std::max(tip, fb);
}

// Damped (semismooth) Newton with Broyden updates of the shooting map's Jacobian and fresh
// exact (dual-number) Jacobians whenever the quasi-Newton step stops making progress.
NewtonOutcome newton(const Problem& pb, Eigen::VectorXd x, const Eigen::MatrixXd* warm_jf,
                     const CosseratOptions& options) {
  NewtonOutcome out;
  Eigen::VectorXd F;
  bool feasible = evalF(pb, x, F, out.shot, out.integrations);
  // Displacement drive: a guess with too much tension can compress the rod through; halve the
  // guessed tensions (down to none, where the rod equations always hold) and let Newton and
  // its line search climb to the solution from a feasible point.
  for (int k = 0; !feasible && pb.displacement && k <= 8; ++k) {
    x.tail(x.size() - 3) *= k < 8 ? 0.5 : 0.0;
    feasible = evalF(pb, x, F, out.shot, out.integrations);
  }
  if (!feasible) {
    out.status = SolveStatus::kIntegrationFailed;
    out.message =
        "rod equations broke down at the initial guess (a tendon path or the backbone "
        "compressed to zero length: load beyond the model's range)";
    return out;
  }
  Eigen::MatrixXd JF;
  bool fresh = false;
  if (warm_jf && warm_jf->rows() == pb.unknowns() && warm_jf->cols() == pb.unknowns()) {
    JF = *warm_jf;
  } else {
    if (!exactJacobian(pb, x, F, JF, out.integrations)) {
      out.status = SolveStatus::kIntegrationFailed;
      out.message = "Jacobian of the shooting map failed at the initial guess";
      return out;
    }
    ++out.jacobians;
    fresh = true;
  }
  Eigen::VectorXd H = systemResidual(pb, x, F);
  bool converged = false;
  double residual = convergenceResidual(pb, H, options.moment_tolerance_Nmm,
                                        options.length_tolerance_mm, &converged);
  for (int it = 0; it < options.max_iterations && !converged; ++it) {
    out.iterations = it + 1;
    const Eigen::MatrixXd JH = systemJacobian(pb, x, F, JF);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(JH);
    Eigen::VectorXd dx = lu.solve(-H);
    const bool usable = lu.isInvertible() && dx.allFinite();
    // Backtracking line search on 0.5 |H|^2 (Armijo, sigma = 1e-4).
    const double merit = 0.5 * H.squaredNorm();
    bool accepted = false;
    Eigen::VectorXd x_new, F_new, H_new;
    ShotOutput shot_new;
    for (double t = 1.0; usable && t > 1.0 / 1024.0; t *= 0.5) {
      x_new = x + t * dx;
      if (!evalF(pb, x_new, F_new, shot_new, out.integrations)) continue;
      H_new = systemResidual(pb, x_new, F_new);
      if (0.5 * H_new.squaredNorm() <= (1.0 - 2e-4 * t) * merit) {
        accepted = true;
        break;
      }
    }
    if (!accepted && fresh) {
      // The (semi)smooth Newton direction is no descent direction for the merit: this happens
      // near kinks of the Fischer-Burmeister function. Fall back on steepest descent of
      // |H|^2 / 2 (gradient JH^T H), starting from the step that minimises its linear model.
      const Eigen::VectorXd grad = JH.transpose() * H;
      const double curvature = (JH * grad).squaredNorm();
      const double t0 = curvature > 0.0 ? grad.squaredNorm() / curvature : 0.0;
      for (double t = t0; t > 1e-12 * t0 && grad.allFinite(); t *= 0.5) {
        x_new = x - t * grad;
        if (!evalF(pb, x_new, F_new, shot_new, out.integrations)) continue;
        H_new = systemResidual(pb, x_new, F_new);
        if (0.5 * H_new.squaredNorm() <= merit - 1e-4 * t * grad.squaredNorm()) {
          accepted = true;
          break;
        }
      }
      if (!accepted) {
        out.message = fmt("line search failed with a fresh Jacobian (residual %.3g)", residual);
        out.x = x;
        out.residual = residual;
        return out;
      }
    }
    if (!accepted) {
      if (!exactJacobian(pb, x, F, JF, out.integrations)) {
        out.message = "Jacobian of the shooting map failed";
        out.x = x;
        out.residual = residual;
        return out;
      }
      ++out.jacobians;
      fresh = true;
      continue;
    }
    // Broyden's rank-one update keeps JF consistent with the step just taken.
    const Eigen::VectorXd s = x_new - x;
    const double ss = s.squaredNorm();
    if (ss > 0.0) JF += ((F_new - F) - JF * s) * (s.transpose() / ss);
    const double old_merit = merit;
    x = x_new;
    F = F_new;
    H = H_new;
    out.shot = shot_new;
    residual = convergenceResidual(pb, H, options.moment_tolerance_Nmm, options.length_tolerance_mm,
                                   &converged);
    fresh = false;
    // Slow progress on an updated Jacobian: refresh it before the next step.
    if (!converged && 0.5 * H.squaredNorm() > 0.25 * old_merit) {
      if (exactJacobian(pb, x, F, JF, out.integrations)) {
        ++out.jacobians;
        fresh = true;
      }
    }
  }
  out.x = x;
  out.JF = JF;
  out.residual = residual;
  if (converged) {
    out.status = SolveStatus::kOk;
    out.message = fmt("converged: residual %.2g after %d iterations", residual, out.iterations);
  } else {
    out.message =
        fmt("no convergence in %d iterations (residual %.3g)", options.max_iterations, residual);
  }
  return out;
}

// d tip / d command at a converged solution, by the implicit function theorem. With the
// unknowns y = (base moment, tensions of the taut tendons) and G(y) = [tip moment residual;
// path length - stretch of every taut tendon], the solution satisfies G(y) = [0; rest - q]
// (displacement drive, q the pulls), so G_y dy/dq = [0; -I] and
// d tip/dq = tip_y dy/dq; slack tendons (tension 0, positive slack) stay slack under a small
// change, so their columns are zero: the Jacobian of the active set. Tension drive: the
// tensions are parameters, G = tip moment residual (3), dM0/dtau = -G_M^-1 G_tau and
// d tip/dtau = tip_M dM0/dtau + tip_tau. The exact columns also refresh JF (the warm start's).
bool tipJacobian(const Problem& pb, const Eigen::VectorXd& x, const ShotOutput& shot,
                 bool slack_as_taut, CosseratResult& result, Eigen::MatrixXd& JF,
                 int& integrations) {
  const Model& m = *pb.model;
  const int n = pb.unknowns();
  std::vector<int> taut;   // tendon indices whose columns matter
  std::vector<int> slack;  // slack tendons given the column of taking up their slack
  std::vector<int> cols = {0, 1, 2};
  Problem tension_pb = pb;
  Eigen::VectorXd xt = x;
  if (pb.displacement) {
    for (int i = 0; i < m.tendon_count; ++i) {
      const double a = std::max(0.0, x(3 + i)) * m.tendons[i].compliance_mm_per_N;
      const double b =
          pb.cmd_length_mm[i] - (shot.length_mm[i] - m.tendons[i].stretch_mm_per_N * x(3 + i));
      // Complementarity holds to the tolerance: the larger of the two is the one not at zero.
      if (a >= b) {
        taut.push_back(i);
        cols.push_back(3 + i);
      } else if (slack_as_taut) {
        slack.push_back(i);
        cols.push_back(3 + i);
      }
    }
  } else {
    // Differentiate with respect to the fixed tensions: treat them as unknowns of a
    // displacement-shaped problem so the same dual-number pass seeds them.
    (void)slack_as_taut;  // no slack in the tension drive
    tension_pb.displacement = true;
    xt.resize(3 + m.tendon_count);
    xt.head<3>() = x.head<3>();
    for (int i = 0; i < m.tendon_count; ++i) {
      xt(3 + i) = pb.tau_fixed[i];
      taut.push_back(i);
      cols.push_back(3 + i);
    }
  }
  Eigen::MatrixXd full;
  Eigen::Matrix<double, 6, Eigen::Dynamic> tip_y;
  if (!jetColumns(tension_pb, xt, cols, full, &tip_y, integrations)) return false;
  const int a = static_cast<int>(taut.size());
  result.tip_jacobian.setZero(6, m.tendon_count);
  if (pb.displacement) {
    // d tip / d q of the tendons in `set` with exactly those taut; false if G is singular.
    auto solveSet = [&](const std::vector<int>& set, Eigen::MatrixXd& dtip) {
      const int k = static_cast<int>(set.size());
      Eigen::MatrixXd G(3 + k, 3 + k), tip_r(6, 3 + k);
      for (int c = 0; c < 3 + k; ++c) {
        const int j = c < 3 ? c : 3 + set[c - 3];
        tip_r.col(c) = tip_y.col(j);
        for (int r = 0; r < 3; ++r) G(r, c) = full(r, j);
        for (int r = 0; r < k; ++r) G(3 + r, c) = full(3 + set[r], j);
      }
      Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(3 + k, k);
      rhs.bottomRows(k) = -Eigen::MatrixXd::Identity(k, k);
      Eigen::FullPivLU<Eigen::MatrixXd> lu(G);
      if (!lu.isInvertible()) return false;
      dtip = tip_r * lu.solve(rhs);
      return true;
    };
    Eigen::MatrixXd dtip;
    if (!solveSet(taut, dtip)) return false;
    for (int r = 0; r < a; ++r) result.tip_jacobian.col(taut[r]) = dtip.col(r);
    // One slack tendon at a time joins the taut set: the linearisation at the same shape of
    // pulling it in once its slack is taken up. A set the rod cannot hold (singular) leaves
    // the column at zero.
    std::vector<int> with = taut;
    with.push_back(0);
    for (int i : slack) {
      with.back() = i;
      if (solveSet(with, dtip)) result.tip_jacobian.col(i) = dtip.col(a);
    }
    // The exact columns at the solution make the next warm start's Jacobian.
    if (JF.rows() == n && JF.cols() == n) {
      for (int c : cols) JF.col(c) = full.col(c);
    }
  } else {
    const Mat3 G_m = full.topLeftCorner<3, 3>();
    Eigen::FullPivLU<Mat3> lu(G_m);
    if (!lu.isInvertible()) return false;
    const Eigen::MatrixXd dm = -lu.solve(full.block(0, 3, 3, m.tendon_count));
    result.tip_jacobian = tip_y.leftCols<3>() * dm + tip_y.block(0, 3, 6, m.tendon_count);
    if (JF.rows() == 3 && JF.cols() == 3) JF = G_m;
  }
  return result.tip_jacobian.allFinite();
}

CosseratResult failure(SolveStatus status, const std::string& message) {
  CosseratResult r;
  r.status = status;
  r.message = message;
  return r;
}

// Shared tail of both drives: solve, then fill the result (and the warm start on success).
CosseratResult solve(const Problem& pb, const Model& model, Eigen::VectorXd x0,
                     const Eigen::MatrixXd* warm_jf, const CosseratOptions& options,
                     CosseratWarmStart* warm) {
  NewtonOutcome nw = newton(pb, std::move(x0), warm_jf, options);
  CosseratResult result;
  result.status = nw.status;
  result.message = nw.message;
  result.iterations = nw.iterations;
  result.integrations = nw.integrations;
  result.jacobians = nw.jacobians;
  result.residual = nw.residual;
  if (!result.ok()) return result;

  std::array<double, kMaxTotalTendons> tau = pb.tau_fixed;
  if (pb.displacement) {
    // FB converged to length_tolerance: a tension of -1e-12 N is a zero, and so is a tension
    // within the tolerance on a tendon whose slack is the larger of the pair (slack).
    for (int i = 0; i < model.tendon_count; ++i) {
      tau[i] = std::max(0.0, nw.x(3 + i));
      const double a = tau[i] * model.tendons[i].compliance_mm_per_N;
      const double b =
          pb.cmd_length_mm[i] - nw.shot.length_mm[i] + model.tendons[i].stretch_mm_per_N * tau[i];
      if (a < b && a <= options.length_tolerance_mm) {
        tau[i] = 0.0;
        nw.x(3 + i) = 0.0;
      }
    }
  }
  ShotOutput shot = nw.shot;
  if (options.record_samples) {
    Recorder rec{&result.samples, &result.frames};
    ++result.integrations;
    if (!detail::shoot(model, nw.x.head<3>(), tau.data(), shot, &rec)) {
      return failure(SolveStatus::kIntegrationFailed, "recording pass failed at the solution");
    }
  }
  result.frames.tip = shot.tip;
  result.min_disc_clearance_mm = shot.min_clearance_mm;
  if (shot.min_clearance_mm < 0.0) {
    result.message += fmt("; warning: disc rims overlap by %.3g mm (contact is not modelled)",
                          -shot.min_clearance_mm);
  }
  for (int i = 0; i < model.tendon_count; ++i) {
    const CosseratTendon& t = model.tendons[i];
    result.tensions_N(t.segment, t.index) = tau[i];
    result.length_change_mm(t.segment, t.index) = t.rest_length_mm - shot.length_mm[i];
    result.slack_mm(t.segment, t.index) =
        pb.displacement ? pb.cmd_length_mm[i] + t.stretch_mm_per_N * tau[i] - shot.length_mm[i]
                        : 0.0;
  }
  if (options.tip_jacobian && !tipJacobian(pb, nw.x, nw.shot, options.tip_jacobian_slack_as_taut,
                                           result, nw.JF, result.integrations)) {
    return failure(SolveStatus::kIntegrationFailed, "tip Jacobian failed at the solution");
  }
  // The base plate holds the spine against the external loads (composite N(0), M(0)).
  result.base_force_N = -model.base_force_N;
  result.base_moment_Nmm = -nw.x.head<3>();
  if (warm) {
    warm->valid = true;
    warm->displacement = pb.displacement;
    warm->tendon_count = model.tendon_count;
    warm->unknowns.resize(3 + model.tendon_count);
    warm->unknowns.head<3>() = nw.x.head<3>();
    for (int i = 0; i < model.tendon_count; ++i) warm->unknowns(3 + i) = tau[i];
    warm->jacobian = nw.JF;
  }
  return result;
}

// Continuation in the load when Newton fails on the full command (large compounded pulls of
// the paper mapping, far from the warm start): the pulls are scaled by lambda from 0 to 1, each
// stage warm-started from the last, halving the step when a stage fails (down to 1/1024).
// Every stage is an equilibrium of its own pulls, so the path follows the physical branch.
CosseratResult continuation(const Problem& pb, const Model& model, const CosseratOptions& options,
                            CosseratWarmStart* warm, const CosseratResult& direct) {
  CosseratWarmStart stage_warm;
  int iterations = direct.iterations, integrations = direct.integrations,
      jacobians = direct.jacobians;
  double lambda = 0, step = 0.25;
  CosseratOptions stage_options = options;
  stage_options.record_samples = false;
  CosseratResult last = direct;
  while (lambda < 1.0) {
    const double next = std::min(1.0, lambda + step);
    Problem stage = pb;
    for (int i = 0; i < model.tendon_count; ++i) {
      const double rest = model.tendons[i].rest_length_mm;
      stage.cmd_length_mm[i] = rest - next * (rest - pb.cmd_length_mm[i]);
    }
    Eigen::VectorXd x0(3 + model.tendon_count);
    x0.head<3>() = detail::straightBaseMoment(model);
    x0.tail(model.tendon_count).setZero();
    const Eigen::MatrixXd* jf = nullptr;
    if (stage_warm.valid) {
      x0 = stage_warm.unknowns;
      jf = &stage_warm.jacobian;
    }
    CosseratWarmStart attempt = stage_warm;
    const bool final_stage = next >= 1.0;
    last = solve(stage, model, x0, jf, final_stage ? options : stage_options, &attempt);
    iterations += last.iterations;
    integrations += last.integrations;
    jacobians += last.jacobians;
    if (last.ok()) {
      lambda = next;
      stage_warm = attempt;
      step = std::min(0.5, 2.0 * step);
    } else {
      step *= 0.5;
      if (step < 1.0 / 1024.0) break;
    }
  }
  if (!last.ok()) {
    CosseratResult failed = direct;
    failed.message += fmt("; continuation in the load stalled at %.3g of the command", lambda);
    failed.iterations = iterations;
    failed.integrations = integrations;
    failed.jacobians = jacobians;
    return failed;
  }
  last.iterations = iterations;
  last.integrations = integrations;
  last.jacobians = jacobians;
  last.message += " (continuation in the load)";
  if (warm) *warm = stage_warm;
  return last;
}

}  // namespace

TendonValues fromPulls(const TendonPulls& pulls) {
  TendonValues v;
  for (int i = 0; i < kMaxSegments; ++i) {
    for (int k = 0; k < kMaxTendons; ++k) v(i, k) = pulls.pull_mm[i][k];
  }
  return v;
}

const char* solveStatusName(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOk:
      return "ok";
    case SolveStatus::kInvalidInput:
      return "invalid-input";
    case SolveStatus::kNotConverged:
      return "not-converged";
    case SolveStatus::kIntegrationFailed:
      return "integration-failed";
  }
  return "unknown";
}

CosseratResult solveTensions(const RobotDescription& desc, const TendonValues& tensions_N,
                             const CosseratOptions& options, CosseratWarmStart* warm) {
  const std::string bad = validateForCosserat(desc);
  if (!bad.empty()) return failure(SolveStatus::kInvalidInput, bad);
  return solveTensions(buildCosseratModel(desc), tensions_N, options, warm);
}

CosseratResult solveTensions(const CosseratModel& params, const TendonValues& tensions_N,
                             const CosseratOptions& options, CosseratWarmStart* warm) {
  std::string bad = validateCosseratModel(params);
  if (bad.empty()) bad = validateOptions(options);
  if (!bad.empty()) return failure(SolveStatus::kInvalidInput, bad);
  const Model model = detail::prepareModel(params, options);
  Problem pb;
  pb.model = &model;
  pb.displacement = false;
  for (int i = 0; i < model.tendon_count; ++i) {
    const CosseratTendon& t = model.tendons[i];
    const double tau = tensions_N(t.segment, t.index);
    if (!(tau >= 0.0) || !std::isfinite(tau)) {
      return failure(SolveStatus::kInvalidInput,
                     "tensions_N[" + std::to_string(t.segment) + "][" + std::to_string(t.index) +
                         "]: must be finite and >= 0 (a tendon cannot push)");
    }
    pb.tau_fixed[i] = tau;
  }
  Eigen::VectorXd x0 = detail::straightBaseMoment(model);
  Eigen::MatrixXd jf;
  const Eigen::MatrixXd* warm_jf = nullptr;
  if (warm && warm->valid && warm->tendon_count == model.tendon_count &&
      warm->unknowns.size() == 3 + model.tendon_count) {
    x0 = warm->unknowns.head<3>();
    if (warm->jacobian.rows() >= 3 && warm->jacobian.cols() >= 3) {
      jf = warm->jacobian.topLeftCorner(3, 3);
      warm_jf = &jf;
    }
  }
  return solve(pb, model, x0, warm_jf, options, warm);
}

CosseratResult solveDisplacements(const RobotDescription& desc,
                                  const TendonValues& displacements_mm,
                                  const CosseratOptions& options, CosseratWarmStart* warm) {
  const std::string bad = validateForCosserat(desc);
  if (!bad.empty()) return failure(SolveStatus::kInvalidInput, bad);
  return solveDisplacements(buildCosseratModel(desc), displacements_mm, options, warm);
}

CosseratResult solveDisplacements(const CosseratModel& params, const TendonValues& displacements_mm,
                                  const CosseratOptions& options, CosseratWarmStart* warm) {
  std::string bad = validateCosseratModel(params);
  if (bad.empty()) bad = validateOptions(options);
  if (!bad.empty()) return failure(SolveStatus::kInvalidInput, bad);
  const Model model = detail::prepareModel(params, options);
  Problem pb;
  pb.model = &model;
  pb.displacement = true;
  double c_sum = 0, r_sum = 0;
  for (int i = 0; i < model.tendon_count; ++i) {
    const CosseratTendon& t = model.tendons[i];
    // The servo's pull plus the calibrated zero and the pretension's equivalent pull.
    const double q = displacements_mm(t.segment, t.index) + t.zero_offset_mm + t.pretension_pull_mm;
    if (!std::isfinite(q)) {
      return failure(SolveStatus::kInvalidInput, "displacements_mm[" + std::to_string(t.segment) +
                                                     "][" + std::to_string(t.index) +
                                                     "]: not finite");
    }
    if (!(q < t.rest_length_mm)) {
      return failure(SolveStatus::kInvalidInput, "displacement longer than the tendon's path");
    }
    pb.cmd_length_mm[i] = t.rest_length_mm - q;
    c_sum += t.compliance_mm_per_N;
    r_sum += t.r_mm.norm();
  }
  if (model.tendon_count > 0 && r_sum > 0.0) {
    // A moment M bends the spine like a tension M / r: c / r turns it into millimetres.
    pb.tip_scale = (c_sum / model.tendon_count) / (r_sum / model.tendon_count);
  }
  Eigen::VectorXd x0(3 + model.tendon_count);
  x0.head<3>() = detail::straightBaseMoment(model);
  for (int i = 0; i < model.tendon_count; ++i) {
    // Cold guess: each pulled tendon alone against the straight spine's compliance.
    const double q = model.tendons[i].rest_length_mm - pb.cmd_length_mm[i];
    x0(3 + i) = std::max(0.0, q) / model.tendons[i].compliance_mm_per_N;
  }
  const Eigen::MatrixXd* warm_jf = nullptr;
  if (warm && warm->valid && warm->tendon_count == model.tendon_count &&
      warm->unknowns.size() == x0.size()) {
    x0 = warm->unknowns;
    if (warm->displacement && warm->jacobian.rows() == x0.size()) warm_jf = &warm->jacobian;
  }
  CosseratResult direct = solve(pb, model, x0, warm_jf, options, warm);
  if (direct.ok()) return direct;
  return continuation(pb, model, options, warm, direct);
}

CosseratResult solveDisplacements(const RobotDescription& desc, const TendonPulls& displacements_mm,
                                  const CosseratOptions& options, CosseratWarmStart* warm) {
  return solveDisplacements(desc, fromPulls(displacements_mm), options, warm);
}

}  // namespace endo::host::mechanics
