// Calibration fit (fit.hpp): Ceres over whole-pass predictions with a shared cache.
#include "endo/host/calibration/fit.hpp"

#include <ceres/ceres.h>

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>

#include "endo/core/angles.h"
#include "endo/host/calibration/evaluation.hpp"

namespace endo::host::calibration {

namespace {

using mechanics::TendonValues;

// Predicts the fitted rows for a parameter vector and keeps the last residuals and Jacobian,
// so that the per-row cost functions Ceres calls one after another share one pass.
class PassEvaluator {
 public:
  PassEvaluator(const RobotDescription& robot, ShapeModel model,
                const std::vector<Parameter>& params, std::vector<TendonValues> displacements,
                std::vector<Eigen::Vector3d> measured, const PredictOptions& options)
      : robot_(robot),
        model_(model),
        params_(params),
        displacements_(std::move(displacements)),
        measured_(std::move(measured)),
        options_(options) {}

  size_t rows() const { return measured_.size(); }
  size_t parameterCount() const { return params_.size(); }

  // Residuals (and the Jacobian when asked) at x; false when a row cannot be predicted.
  bool evaluate(const double* x, bool jacobian) {
    const std::vector<double> v(x, x + params_.size());
    if (v != res_x_) {
      res_ok_ = pass(v, res_);
      res_x_ = v;
    }
    if (!res_ok_) return false;
    if (jacobian && v != jac_x_) {
      jac_ok_ = computeJacobian(v);
      jac_x_ = v;
    }
    return !jacobian || jac_ok_;
  }
  const double* residual(size_t row) const { return &res_[3 * row]; }
  // Row-major 3 x p block of row `row`.
  double jacobian(size_t row, int r, size_t p) const {
    return jac_(static_cast<Eigen::Index>(3 * row + static_cast<size_t>(r)),
                static_cast<Eigen::Index>(p));
  }
  const Eigen::MatrixXd& jacobianMatrix() const { return jac_; }
  const std::vector<double>& residuals() const { return res_; }

  // Which rows fail at x (for leaving them out before the fit).
  std::vector<bool> failures(const std::vector<double>& x) const {
    const std::vector<TipPrediction> p = predictTips(apply(x), model_, displacements_, options_);
    std::vector<bool> out;
    out.reserve(p.size());
    for (const TipPrediction& t : p) out.push_back(!t.ok);
    return out;
  }
  RobotDescription apply(const std::vector<double>& x) const {
    RobotDescription r = robot_;
    ensureCorrections(r);
    for (size_t i = 0; i < params_.size(); ++i) params_[i].set(r, x[i]);
    return r;
  }

 private:
  bool pass(const std::vector<double>& x, std::vector<double>& out) const {
    const std::vector<TipPrediction> p = predictTips(apply(x), model_, displacements_, options_);
    out.assign(3 * p.size(), 0.0);
    for (size_t i = 0; i < p.size(); ++i) {
      if (!p[i].ok) return false;
      for (int a = 0; a < 3; ++a)
        out[3 * i + static_cast<size_t>(a)] = p[i].point_mm[a] - measured_[i][a];
    }
    return true;
  }
  bool computeJacobian(const std::vector<double>& x) {
    jac_.resize(static_cast<Eigen::Index>(res_.size()), static_cast<Eigen::Index>(params_.size()));
    std::vector<double> shifted;
    for (size_t j = 0; j < params_.size(); ++j) {
      std::vector<double> xp = x;
      double h = params_[j].step;
      if (xp[j] + h > params_[j].upper) h = -h;  // stay inside the bounds
      xp[j] += h;
      if (!pass(xp, shifted)) return false;
      for (size_t i = 0; i < res_.size(); ++i) {
        jac_(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
            (shifted[i] - res_[i]) / h;
      }
    }
    return true;
  }

  const RobotDescription& robot_;
  ShapeModel model_;
  const std::vector<Parameter>& params_;
  std::vector<TendonValues> displacements_;
  std::vector<Eigen::Vector3d> measured_;
  PredictOptions options_;
  std::vector<double> res_x_, jac_x_, res_;
  bool res_ok_ = false, jac_ok_ = false;
  Eigen::MatrixXd jac_;
};

class RowCost : public ceres::CostFunction {
 public:
  RowCost(PassEvaluator* evaluator, size_t row) : evaluator_(evaluator), row_(row) {
    set_num_residuals(3);
    mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(evaluator->parameterCount()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const bool want_j = jacobians && jacobians[0];
    if (!evaluator_->evaluate(parameters[0], want_j)) return false;
    const double* r = evaluator_->residual(row_);
    for (int a = 0; a < 3; ++a) residuals[a] = r[a];
    if (want_j) {
      const size_t p = evaluator_->parameterCount();
      for (int a = 0; a < 3; ++a)
        for (size_t j = 0; j < p; ++j)
          jacobians[0][static_cast<size_t>(a) * p + j] = evaluator_->jacobian(row_, a, j);
    }
    return true;
  }

 private:
  PassEvaluator* evaluator_;
  size_t row_;
};

class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(const FitProgress& progress, std::string prefix)
      : progress_(progress), prefix_(std::move(prefix)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (progress_) {
      char line[160];
      std::snprintf(line, sizeof line, "%s iteration %d: cost %.6g, step %s", prefix_.c_str(),
                    s.iteration, s.cost, s.step_is_successful ? "taken" : "rejected");
      progress_(line);
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const FitProgress& progress_;
  std::string prefix_;
};

ceres::LossFunction* makeLoss(const std::string& name, double scale_mm) {
  // Ceres' robust losses act on the squared norm of a row's 3-vector: scale^2 sets the knee.
  const double a = scale_mm;
  if (name == "huber") return new ceres::HuberLoss(a);
  if (name == "cauchy") return new ceres::CauchyLoss(a);
  if (name == "soft_l1") return new ceres::SoftLOneLoss(a);
  if (name == "none") return nullptr;
  throw std::invalid_argument("unknown loss '" + name + "' (huber, cauchy, soft_l1, none)");
}

bool has(const std::vector<std::string>& groups, const char* g) {
  return std::find(groups.begin(), groups.end(), g) != groups.end();
}

// Sets the base placement so that the predictions at x best match the measured tips.
void registerBase(PassEvaluator& ev, const std::vector<Parameter>& params, std::vector<double>& x,
                  const std::vector<TendonValues>& displacements,
                  const std::vector<Eigen::Vector3d>& measured, ShapeModel model,
                  const PredictOptions& options) {
  RobotDescription r = ev.apply(x);
  const std::vector<TipPrediction> p = predictTips(r, model, displacements, options);
  std::vector<Eigen::Vector3d> from, to;
  for (size_t i = 0; i < p.size(); ++i) {
    if (!p[i].ok) continue;
    from.push_back(p[i].point_mm);
    to.push_back(measured[i]);
  }
  if (from.size() < 3) return;
  const RigidTransform reg = fitRigid(from, to);
  const Eigen::Matrix3d r0 = rotationFromVector_deg(Eigen::Vector3d(r.tracker.base_rotation_deg));
  const Eigen::Vector3d t0(r.tracker.base_position_mm);
  const Eigen::Vector3d rot = rotationVector_deg(reg.rotation * r0);
  const Eigen::Vector3d pos = reg.rotation * t0 + reg.translation;
  for (size_t i = 0; i < params.size(); ++i) {
    if (params[i].key == "base_rotation_deg") x[i] = rot[params[i].element];
    if (params[i].key == "base_position_mm") x[i] = pos[params[i].element];
  }
}

struct StageResult {
  std::vector<double> x;
  bool converged = false;
  std::string message;
  int iterations = 0;
  double cost_initial = 0, cost_final = 0;
};

StageResult runStage(const RobotDescription& robot, ShapeModel model,
                     const std::vector<Parameter>& params, const std::vector<double>& x0,
                     const std::vector<TendonValues>& displacements,
                     const std::vector<Eigen::Vector3d>& measured, const FitOptions& options,
                     int starts, const FitProgress& progress, int* starts_run) {
  PassEvaluator ev(robot, model, params, displacements, measured, options.predict);
  const double scale =
      options.loss_scale_mm > 0 ? options.loss_scale_mm : 0.01 * robot.spineLength_mm();
  std::mt19937 rng(options.seed);
  StageResult best;
  best.cost_final = std::numeric_limits<double>::infinity();
  const bool fit_base = has(options.groups, "base");
  for (int start = 0; start < starts; ++start) {
    std::vector<double> x = x0;
    if (start > 0) {
      for (size_t i = 0; i < params.size(); ++i) {
        if (params[i].group == "base") continue;
        std::uniform_real_distribution<double> u(-0.1, 0.1);
        x[i] = std::clamp(x[i] + u(rng) * (params[i].upper - params[i].lower), params[i].lower,
                          params[i].upper);
      }
    }
    if (fit_base) registerBase(ev, params, x, displacements, measured, model, options.predict);
    for (size_t i = 0; i < params.size(); ++i)
      x[i] = std::clamp(x[i], params[i].lower, params[i].upper);
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    ceres::LossFunction* loss = makeLoss(options.loss, scale);
    for (size_t row = 0; row < measured.size(); ++row) {
      // Each block needs its own loss object (the problem owns and deletes them).
      problem.AddResidualBlock(new RowCost(&ev, row),
                               row == 0 ? loss : makeLoss(options.loss, scale), x.data());
    }
    for (size_t i = 0; i < params.size(); ++i) {
      problem.SetParameterLowerBound(x.data(), static_cast<int>(i), params[i].lower);
      problem.SetParameterUpperBound(x.data(), static_cast<int>(i), params[i].upper);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = options.max_iterations;
    so.function_tolerance = 1e-9;
    so.parameter_tolerance = 1e-9;
    so.gradient_tolerance = 1e-12;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    char prefix[64];
    std::snprintf(prefix, sizeof prefix, "%s start %d/%d", shapeModelName(model), start + 1,
                  starts);
    ProgressCallback callback(progress, prefix);
    so.callbacks.push_back(&callback);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    ++*starts_run;
    const bool converged = summary.termination_type == ceres::CONVERGENCE;
    if (progress) {
      char line[200];
      std::snprintf(line, sizeof line, "%s: %s after %d iterations, cost %.6g -> %.6g", prefix,
                    converged ? "converged" : "NOT converged",
                    static_cast<int>(summary.iterations.size()), summary.initial_cost,
                    summary.final_cost);
      progress(line);
    }
    best.iterations += static_cast<int>(summary.iterations.size());
    if (start == 0) best.cost_initial = summary.initial_cost;
    if (summary.IsSolutionUsable() && summary.final_cost < best.cost_final) {
      best.x = x;
      best.cost_final = summary.final_cost;
      best.converged = converged;
      best.message = summary.message;
    }
  }
  if (best.x.empty()) {
    best.x = x0;
    best.message = "no start gave a usable solution";
  }
  return best;
}

}  // namespace

std::vector<std::string> singleTendonFirstStep(RobotDescription& robot, const Dataset& data,
                                               const std::vector<TendonValues>& displacements,
                                               bool angles, bool zeros) {
  std::vector<std::string> notes;
  ensureCorrections(robot);
  // Rows with exactly one tendon pulled.
  struct Pull {
    double pull_mm;
    Eigen::Vector3d tip;
  };
  std::map<std::pair<int, int>, std::vector<Pull>> singles;
  std::vector<Eigen::Vector3d> rest_tips;
  for (size_t r = 0; r < data.rows.size(); ++r) {
    if (data.rows[r].split != Split::kTrain) continue;
    int pulled = 0, ps = -1, pk = -1;
    for (int s = 0; s < robot.segmentCount(); ++s)
      for (int k = 0; k < robot.core.segments[s].tendon_count; ++k)
        if (std::abs(displacements[r](s, k)) > 0.05) {
          ++pulled;
          ps = s;
          pk = k;
        }
    if (pulled == 0) rest_tips.push_back(data.rows[r].tip_mm);
    if (pulled == 1 && displacements[r](ps, pk) > 0)
      singles[{ps, pk}].push_back({displacements[r](ps, pk), data.rows[r].tip_mm});
  }
  if (singles.empty()) return notes;
  // The robot frame: registration of all training rows with the uncalibrated CC model.
  std::vector<Eigen::Vector3d> pred, meas;
  {
    std::vector<TendonValues> d;
    std::vector<size_t> idx;
    for (size_t r = 0; r < data.rows.size(); ++r)
      if (data.rows[r].split == Split::kTrain) {
        d.push_back(displacements[r]);
        idx.push_back(r);
      }
    RobotDescription plain = robot;
    plain.tracker = TrackerPlacement{};
    const std::vector<TipPrediction> p = predictTips(plain, ShapeModel::kConstantCurvature, d);
    for (size_t i = 0; i < p.size(); ++i)
      if (p[i].ok) {
        pred.push_back(p[i].point_mm);
        meas.push_back(data.rows[idx[i]].tip_mm);
      }
  }
  if (pred.size() < 3) return notes;
  const RigidTransform to_tracker = fitRigid(pred, meas);
  const Eigen::Matrix3d rt = to_tracker.rotation.transpose();
  auto robot_frame = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(rt * (p - to_tracker.translation));
  };
  Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  for (const auto& t : rest_tips) rest += robot_frame(t);
  if (!rest_tips.empty()) rest /= static_cast<double>(rest_tips.size());
  for (const auto& [key, pulls] : singles) {
    if (pulls.size() < 3) continue;
    const auto [s, k] = key;
    // Direction: mean lateral direction of the tip, weighted by how far it moved.
    Eigen::Vector2d dir = Eigen::Vector2d::Zero();
    std::vector<std::pair<double, double>> lateral;  // pull, lateral distance
    for (const Pull& p : pulls) {
      const Eigen::Vector3d q = robot_frame(p.tip);
      const Eigen::Vector2d xy(q.x() - (rest_tips.empty() ? 0.0 : rest.x()),
                               q.y() - (rest_tips.empty() ? 0.0 : rest.y()));
      dir += xy;
      lateral.push_back({p.pull_mm, xy.norm()});
    }
    char note[200];
    if (angles && dir.norm() > 1.0) {
      const double nominal = robot.core.segments[s].tendons[k].angle_rad;
      double offset = std::atan2(dir.y(), dir.x()) - nominal;
      offset = std::remainder(offset, 2 * kPi) * 180 / kPi;
      if (std::abs(offset) < 30) {
        robot.corrections[static_cast<size_t>(s)].tendons[static_cast<size_t>(k)].angle_offset_deg =
            offset;
        std::snprintf(
            note, sizeof note,
            "first step: segment %d tendon %d angle offset %.2f deg from %zu single pulls", s + 1,
            k + 1, offset, pulls.size());
        notes.push_back(note);
      }
    }
    if (zeros) {
      // Line through (pull, lateral) over the rows that moved: the pull where it crosses zero is
      // the slack the tendon takes up first.
      double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (const auto& [x, y] : lateral) {
        if (y < 1.0) continue;
        n += 1;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
      }
      const double den = n * sxx - sx * sx;
      if (n >= 3 && den > 1e-9) {
        const double slope = (n * sxy - sx * sy) / den, intercept = (sy - slope * sx) / n;
        if (slope > 0) {
          const double start = -intercept / slope;  // pull at which the tip starts to move
          const double zero = std::clamp(-start, -15.0, 15.0);
          robot.corrections[static_cast<size_t>(s)].tendons[static_cast<size_t>(k)].zero_offset_mm =
              zero;
          std::snprintf(
              note, sizeof note,
              "first step: segment %d tendon %d zero offset %.2f mm from %zu single pulls", s + 1,
              k + 1, zero, pulls.size());
          notes.push_back(note);
        }
      }
    }
  }
  return notes;
}

FitReport calibrate(const RobotDescription& robot_in, const Dataset& data,
                    const FitOptions& options, const FitProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  FitReport report;
  report.model = options.model;
  RobotDescription robot = robot_in;
  ensureCorrections(robot);
  const std::vector<Parameter> params = parameterRegistry(robot, options.model, options.groups);
  if (params.empty()) throw std::invalid_argument("no parameters to fit (give --fit GROUPS)");
  const std::vector<TendonValues> all_disp = commandDisplacements(robot, data);
  if (options.geometric_first && (has(options.groups, "angles") || has(options.groups, "zeros"))) {
    for (const std::string& n : singleTendonFirstStep(
             robot, data, all_disp, has(options.groups, "angles"), has(options.groups, "zeros"))) {
      report.notes.push_back(n);
      if (progress) progress(n);
    }
  }
  // Training rows, in order, thinned evenly to max_rows.
  std::vector<size_t> train;
  for (size_t r = 0; r < data.rows.size(); ++r)
    if (data.rows[r].split == Split::kTrain) train.push_back(r);
  if (train.size() < 2) throw std::invalid_argument("the dataset has fewer than 2 training rows");
  auto thin = [&](size_t limit) {
    std::vector<size_t> out;
    if (limit == 0 || train.size() <= limit) return train;
    for (size_t i = 0; i < limit; ++i) out.push_back(train[i * train.size() / limit]);
    return out;
  };
  auto rowsOf = [&](const std::vector<size_t>& idx, std::vector<TendonValues>& d,
                    std::vector<Eigen::Vector3d>& m) {
    d.clear();
    m.clear();
    for (size_t r : idx) {
      d.push_back(all_disp[r]);
      m.push_back(data.rows[r].tip_mm);
    }
  };
  std::vector<double> x(params.size());
  for (size_t i = 0; i < params.size(); ++i)
    x[i] = std::clamp(params[i].get(robot), params[i].lower, params[i].upper);
  for (size_t i = 0; i < params.size(); ++i) {
    ParameterEstimate e;
    e.parameter = params[i];
    e.initial = params[i].get(robot_in);
    report.estimates.push_back(e);
  }
  // Rows the model cannot predict at the start are left out (and counted), so that the
  // solver starts from a valid point.
  auto dropFailures = [&](ShapeModel model, std::vector<size_t> idx,
                          const std::vector<Parameter>& ps, const std::vector<double>& xs) {
    std::vector<TendonValues> d;
    std::vector<Eigen::Vector3d> m;
    rowsOf(idx, d, m);
    PassEvaluator ev(robot, model, ps, d, m, options.predict);
    const std::vector<bool> failed = ev.failures(xs);
    std::vector<size_t> kept;
    for (size_t i = 0; i < idx.size(); ++i)
      if (!failed[i]) kept.push_back(idx[i]);
    report.rows_left_out += static_cast<int>(idx.size() - kept.size());
    return kept;
  };
  StageResult result;
  std::vector<size_t> rows_used;
  if (options.model == ShapeModel::kCosserat && options.stage_with_cc) {
    // Stage 1: constant curvature on the parameters it shares.
    std::vector<std::string> cc_groups;
    for (const std::string& g : options.groups)
      if (g != "torsion" && g != "friction" && g != "gravity") cc_groups.push_back(g);
    const std::vector<Parameter> cc_params =
        parameterRegistry(robot, ShapeModel::kConstantCurvature, cc_groups);
    std::vector<double> xc(cc_params.size());
    for (size_t i = 0; i < cc_params.size(); ++i)
      xc[i] = std::clamp(cc_params[i].get(robot), cc_params[i].lower, cc_params[i].upper);
    std::vector<size_t> idx =
        dropFailures(ShapeModel::kConstantCurvature, thin(options.max_rows), cc_params, xc);
    std::vector<TendonValues> d;
    std::vector<Eigen::Vector3d> m;
    rowsOf(idx, d, m);
    if (progress)
      progress("stage 1: constant curvature on " + std::to_string(idx.size()) + " rows");
    const StageResult cc = runStage(robot, ShapeModel::kConstantCurvature, cc_params, xc, d, m,
                                    options, options.starts, progress, &report.starts_run);
    report.iterations += cc.iterations;
    for (size_t i = 0; i < cc_params.size(); ++i) cc_params[i].set(robot, cc.x[i]);
    for (size_t i = 0; i < params.size(); ++i)
      x[i] = std::clamp(params[i].get(robot), params[i].lower, params[i].upper);
    report.notes.push_back("stage 1 (cc) cost " + std::to_string(cc.cost_initial) + " -> " +
                           std::to_string(cc.cost_final));
  }
  {
    const size_t limit = options.model == ShapeModel::kCosserat
                             ? (options.max_rows ? std::min(options.max_rows, options.cosserat_rows)
                                                 : options.cosserat_rows)
                             : options.max_rows;
    rows_used = dropFailures(options.model, thin(limit), params, x);
    if (rows_used.size() < 2)
      throw std::invalid_argument("the model cannot predict enough training rows to fit");
    std::vector<TendonValues> d;
    std::vector<Eigen::Vector3d> m;
    rowsOf(rows_used, d, m);
    if (progress)
      progress(std::string(shapeModelName(options.model)) + " fit of " +
               std::to_string(params.size()) + " parameters on " +
               std::to_string(rows_used.size()) + " rows");
    const bool staged = options.model == ShapeModel::kCosserat && options.stage_with_cc;
    result = runStage(robot, options.model, params, x, d, m, options, staged ? 1 : options.starts,
                      progress, &report.starts_run);
    report.iterations += result.iterations;
    report.cost_initial = result.cost_initial;
    report.cost_final = result.cost_final;
    report.converged = result.converged;
    report.message = result.message;
    report.rows_fitted = static_cast<int>(rows_used.size());
    // Identifiability at the solution.
    PassEvaluator ev(robot, options.model, params, d, m, options.predict);
    if (ev.evaluate(result.x.data(), true)) {
      const Eigen::MatrixXd& j = ev.jacobianMatrix();
      const std::vector<double>& res = ev.residuals();
      double ssr = 0;
      for (double v : res) ssr += v * v;
      const double dof = std::max<double>(
          1.0, static_cast<double>(res.size()) - static_cast<double>(params.size()));
      const double sigma2 = ssr / dof;
      const Eigen::Index p = j.cols();
      Eigen::VectorXd scale(p);
      for (Eigen::Index c = 0; c < p; ++c) scale(c) = j.col(c).norm() > 0 ? j.col(c).norm() : 1.0;
      const Eigen::MatrixXd js = j * scale.cwiseInverse().asDiagonal();
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(js, Eigen::ComputeThinV);
      const Eigen::VectorXd& sv = svd.singularValues();
      const double tol = 1e-6 * (sv.size() ? sv(0) : 1.0);
      Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(p, p);
      std::vector<bool> undetermined(static_cast<size_t>(p), false);
      for (Eigen::Index k = 0; k < sv.size(); ++k) {
        const Eigen::VectorXd v = svd.matrixV().col(k);
        if (sv(k) > tol) {
          cov += v * v.transpose() / (sv(k) * sv(k));
        } else {
          for (Eigen::Index c = 0; c < p; ++c)
            if (std::abs(v(c)) > 0.2) undetermined[static_cast<size_t>(c)] = true;
        }
      }
      for (Eigen::Index c = 0; c < p; ++c)
        if (j.col(c).norm() == 0) undetermined[static_cast<size_t>(c)] = true;
      cov = sigma2 * scale.cwiseInverse().asDiagonal() * cov * scale.cwiseInverse().asDiagonal();
      for (Eigen::Index c = 0; c < p; ++c) {
        ParameterEstimate& e = report.estimates[static_cast<size_t>(c)];
        e.determined = !undetermined[static_cast<size_t>(c)];
        e.std_error = e.determined ? std::sqrt(std::max(0.0, cov(c, c)))
                                   : std::numeric_limits<double>::infinity();
        if (!e.determined) {
          report.undetermined.push_back(
              e.parameter.name +
              ": the data cannot determine it; needs: " + motionThatDetermines(e.parameter.group));
        }
      }
      for (Eigen::Index a = 0; a < p; ++a)
        for (Eigen::Index b = a + 1; b < p; ++b) {
          if (undetermined[static_cast<size_t>(a)] || undetermined[static_cast<size_t>(b)])
            continue;
          const double rho = cov(a, b) / std::sqrt(cov(a, a) * cov(b, b));
          if (std::abs(rho) > 0.95) {
            report.correlations.push_back(
                {params[static_cast<size_t>(a)].name, params[static_cast<size_t>(b)].name, rho});
          }
        }
    }
  }
  for (size_t i = 0; i < params.size(); ++i) {
    ParameterEstimate& e = report.estimates[i];
    e.value = result.x[i];
    const double span = params[i].upper - params[i].lower;
    e.at_bound = result.x[i] <= params[i].lower + 1e-6 * span ||
                 result.x[i] >= params[i].upper - 1e-6 * span;
    params[i].set(robot, result.x[i]);
  }
  if (report.rows_left_out > 0) {
    report.notes.push_back(
        std::to_string(report.rows_left_out) +
        " training rows could not be predicted at the start and were left out of the fit");
  }
  report.calibrated = robot;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace endo::host::calibration
