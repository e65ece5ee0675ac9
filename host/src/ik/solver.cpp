#include "endo/host/ik/solver.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <utility>

#include "endo/core/angles.h"
#include "endo/host/kinematics.hpp"

namespace endo::host::ik {

namespace {
// Constraint rows outweigh the task so that the damped step satisfies them first.
constexpr double kConstraintWeight = 10.0;

// Two unit vectors across a direction, for the direction residual.
void across(const Eigen::Vector3d& d, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  const Eigen::Vector3d helper =
      std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  u = d.cross(helper).normalized();
  v = d.cross(u);
}

constexpr int kSampledStarts = 4;
constexpr int kSamples = 4096;

// The feasible sampled configurations whose constant-curvature tips are nearest the target.
std::vector<Eigen::VectorXd> nearestSampledStarts(const RobotConfig& robot,
                                                  const ConstraintOptions& rules,
                                                  const Eigen::Vector3d& target, unsigned seed) {
  std::mt19937 rng(seed ^ 0x9e3779b9u);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Pose> poses(kSamples, straightPose());
  for (Pose& pose : poses) {
    for (int s = 0; s < robot.segment_count; ++s) {
      pose.theta1_rad[s] = static_cast<float>(2 * kPi * unit(rng));
      pose.theta2_rad[s] =
          static_cast<float>(std::sqrt(unit(rng)) * robot.segments[s].max_bend_rad);
    }
  }
  std::vector<double> xyz(3 * poses.size());
  tipPositions(robot, poses.data(), poses.size(), xyz.data());
  std::vector<std::pair<double, int>> order(poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    order[k] = {
        (Eigen::Vector3d(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]) - target).squaredNorm(),
        static_cast<int>(k)};
  }
  std::sort(order.begin(), order.end());
  std::vector<Eigen::VectorXd> starts;
  for (size_t k = 0; k < order.size() && starts.size() < static_cast<size_t>(kSampledStarts); ++k) {
    const Pose& pose = poses[static_cast<size_t>(order[k].second)];
    if (checkCommand(robot, pose, rules).feasible) starts.push_back(bendingFromPose(robot, pose));
  }
  return starts;
}

}  // namespace

const char* goalName(SecondaryGoal goal) {
  switch (goal) {
    case SecondaryGoal::kLeastBending:
      return "least-bending";
    case SecondaryGoal::kMidRange:
      return "mid-range";
    default:
      return "closest";
  }
}

SecondaryGoal parseGoal(const std::string& name) {
  if (name == "closest") return SecondaryGoal::kClosest;
  if (name == "least-bending") return SecondaryGoal::kLeastBending;
  if (name == "mid-range") return SecondaryGoal::kMidRange;
  throw std::invalid_argument("unknown goal \"" + name +
                              "\" (use closest, least-bending or mid-range)");
}

const char* ikStatusName(IkStatus status) {
  switch (status) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kUnreachable:
      return "unreachable";
    default:
      return "failed";
  }
}

void tipError(const TipState& tip, const IkTarget& target, double& position_mm, double& angle_rad) {
  position_mm = (tip.position_mm - target.position_mm).norm();
  angle_rad = 0;
  if (target.direction) {
    const Eigen::Vector3d d = target.direction->normalized();
    angle_rad = std::atan2(tip.axis.cross(d).norm(), tip.axis.dot(d));
  }
}

struct IkSolver::Local {
  Eigen::VectorXd x;
  TipState tip;
  TipJacobian jacobian;
  double position_error = 0;
  double angle_error = 0;
  double goal_value = 0;
  bool on_target = false;
  bool stationary = false;
  bool model_failed = false;
  std::string message;
  int iterations = 0;
  int evaluations = 0;
};

IkSolver::IkSolver(std::unique_ptr<TipModel> model, CommandSpace space, const IkOptions& options)
    : model_(std::move(model)), space_(std::move(space)), options_(options) {
  if (!model_) throw std::invalid_argument("IkSolver needs a model");
  lower_ = model_->lower();
  trace_ = std::getenv("ENDO_IK_TRACE") != nullptr;
  upper_ = model_->upper();
}

void IkSolver::project(Eigen::VectorXd& x) const {
  if (model_->bounds() == VariableBounds::kBox) {
    x = x.cwiseMax(lower_).cwiseMin(upper_);
    return;
  }
  for (int i = 0; i + 1 < x.size(); i += 2) {
    const double r = std::hypot(x[i], x[i + 1]);
    if (r > upper_[i]) {
      x[i] *= upper_[i] / r;
      x[i + 1] *= upper_[i] / r;
    }
  }
}

void IkSolver::setWarmStart(const Eigen::VectorXd& x0) {
  if (x0.size() != model_->variableCount())
    throw std::invalid_argument("warm start has the wrong size");
  warm_ = x0;
  warm_valid_ = true;
}

IkSolver::Local IkSolver::localSolve(const IkTarget& target, const Eigen::VectorXd& x0,
                                     const Eigen::VectorXd& reference) {
  Local L;
  const int n = model_->variableCount();
  L.x = x0;
  project(L.x);
  if (!model_->evaluate(L.x, L.tip, &L.jacobian)) {
    L.model_failed = true;
    L.message = model_->message();
    return L;
  }
  L.evaluations = 1;
  const bool with_direction = target.direction.has_value();
  Eigen::Vector3d d = Eigen::Vector3d::UnitZ(), u, v;
  if (with_direction) d = target.direction->normalized();
  across(d, u, v);
  const double w = options_.direction_weight_mm;
  const int m_task = with_direction ? 5 : 3;

  // Task rows and residual at the current point.
  Eigen::MatrixXd At(m_task, n);
  Eigen::VectorXd rt(m_task);
  auto task = [&](const TipState& tip, const TipJacobian& J) {
    rt.head<3>() = target.position_mm - tip.position_mm;
    At.topRows<3>() = J.topRows<3>();
    if (with_direction) {
      rt[3] = -w * u.dot(tip.axis);
      rt[4] = -w * v.dot(tip.axis);
      At.row(3) = w * u.transpose() * J.bottomRows<3>();
      At.row(4) = w * v.transpose() * J.bottomRows<3>();
    }
  };
  // Constraints: the space's plus the bounds, as g >= 0 with gradients.
  std::vector<double> g;
  std::vector<Eigen::VectorXd> G;
  std::vector<double> margin;
  auto constraints = [&](const Eigen::VectorXd& x) {
    g.clear();
    G.clear();
    margin.clear();
    if (space_.constraints) {
      space_.constraints(x, options_.activation_mm, g, G);
      margin.assign(g.size(), options_.constraint_margin_mm);
    }
    const double watch = 0.05;
    if (model_->bounds() == VariableBounds::kBox) {
      for (int i = 0; i < n; ++i) {
        if (x[i] - lower_[i] < watch) {
          g.push_back(x[i] - lower_[i]);
          G.push_back(Eigen::VectorXd::Unit(n, i));
          margin.push_back(0);
        }
        if (upper_[i] - x[i] < watch) {
          g.push_back(upper_[i] - x[i]);
          G.push_back(-Eigen::VectorXd::Unit(n, i));
          margin.push_back(0);
        }
      }
    } else {
      for (int i = 0; i + 1 < n; i += 2) {
        const double r = std::hypot(x[i], x[i + 1]);
        if (upper_[i] - r < watch && r > 1e-9) {
          Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
          grad[i] = -x[i] / r;
          grad[i + 1] = -x[i + 1] / r;
          g.push_back(upper_[i] - r);
          G.push_back(grad);
          margin.push_back(0);
        }
      }
    }
  };
  auto merit = [&](const TipState& tip, const Eigen::VectorXd& x) {
    double p, a;
    tipError(tip, target, p, a);
    double value = p * p;
    if (with_direction)
      value += std::pow(w * u.dot(tip.axis), 2) + std::pow(w * v.dot(tip.axis), 2);
    constraints(x);
    for (size_t c = 0; c < g.size(); ++c) {
      const double excess = margin[c] - g[c];
      if (excess > 0 && g[c] < 0) value += std::pow(kConstraintWeight * excess, 2);
    }
    return value;
  };

  double mu = 1e-6;
  double null_gain = 0.5;
  int rejections = 0;
  int on_target_iterations = 0;
  double current = merit(L.tip, L.x);
  const double floor = 0.25 * options_.position_tolerance_mm * options_.position_tolerance_mm;
  const int limit = options_.max_iterations + options_.goal_iterations;
  Eigen::VectorXd goal_gradient = Eigen::VectorXd::Zero(n);
  for (int it = 0; it < limit; ++it) {
    L.iterations = it + 1;
    task(L.tip, L.jacobian);
    tipError(L.tip, target, L.position_error, L.angle_error);
    constraints(L.x);
    bool violated = false;
    for (double value : g) violated |= value < -1e-9;
    L.on_target = L.position_error <= options_.position_tolerance_mm &&
                  L.angle_error <= options_.direction_tolerance_rad && !violated;
    if (L.on_target) ++on_target_iterations;
    L.goal_value = space_.goal ? space_.goal(L.x, reference, goal_gradient) : 0.0;
    if (L.on_target && (!space_.goal || on_target_iterations > options_.goal_iterations)) break;
    if (!L.on_target && it >= options_.max_iterations) break;

    // Damped least squares over task and active constraint rows, goal in the null space.
    std::vector<int> active;
    for (size_t c = 0; c < g.size(); ++c)
      if (g[c] < margin[c]) active.push_back(static_cast<int>(c));
    Eigen::VectorXd step(n), null_step(n);
    for (int pass = 0; pass < 4; ++pass) {
      const int m = m_task + static_cast<int>(active.size());
      Eigen::MatrixXd A(m, n);
      Eigen::VectorXd r(m);
      A.topRows(m_task) = At;
      r.head(m_task) = rt;
      for (size_t a = 0; a < active.size(); ++a) {
        const int c = active[a];
        A.row(m_task + static_cast<int>(a)) = kConstraintWeight * G[c].transpose();
        r[m_task + static_cast<int>(a)] = kConstraintWeight * std::max(0.0, margin[c] - g[c]);
      }
      Eigen::MatrixXd AAt = A * A.transpose();
      const double scale = std::max(1.0, AAt.diagonal().maxCoeff());
      AAt.diagonal().array() += mu * scale;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(AAt);
      step = A.transpose() * ldlt.solve(r);
      Eigen::VectorXd z = -null_gain * goal_gradient;
      const double z_max = z.cwiseAbs().maxCoeff();
      if (z_max > 0.2) z *= 0.2 / z_max;
      null_step = z - A.transpose() * ldlt.solve(A * z);
      const Eigen::VectorXd total = step + null_step;
      bool added = false;
      for (size_t c = 0; c < g.size(); ++c) {
        if (std::find(active.begin(), active.end(), static_cast<int>(c)) != active.end()) continue;
        if (g[c] + G[c].dot(total) < margin[c]) {
          active.push_back(static_cast<int>(c));
          added = true;
        }
      }
      if (!added) break;
    }
    if (L.on_target && null_step.norm() < 1e-5) break;  // 1e-5 rad: < 1 um of tip
    if (trace_) {
      std::fprintf(stderr,
                   "ik it %d err %.4g mm angle %.3g merit %.4g mu %.2g |step| %.3g |null| %.3g "
                   "active %zu/%zu\n",
                   it, L.position_error, L.angle_error, current, mu, step.norm(), null_step.norm(),
                   active.size(), g.size());
    }
    Eigen::VectorXd trial_x = L.x + step + null_step;
    project(trial_x);
    if ((trial_x - L.x).norm() < 1e-12) {
      L.stationary = true;
      break;
    }
    TipState trial_tip;
    TipJacobian trial_jacobian;
    ++L.evaluations;
    if (!model_->evaluate(trial_x, trial_tip, &trial_jacobian)) {
      mu *= 4;
      ++rejections;
    } else {
      const double trial = merit(trial_tip, trial_x);
      if (trial <= current || trial <= floor) {
        const double gain = current - trial;
        model_->equivalent(trial_x);
        L.x = trial_x;
        L.tip = trial_tip;
        L.jacobian = trial_jacobian;
        mu = std::max(1e-9, mu / 3);
        rejections = 0;
        null_gain = std::min(0.5, null_gain * 1.5);
        // A step that no longer lowers the distance: stationary (unreachable or a local min).
        if (!L.on_target && gain >= 0 && gain < 1e-14 * (1 + current) && step.norm() < 1e-9) {
          L.stationary = true;
          current = trial;
          break;
        }
        current = trial;
        continue;
      }
      mu *= 4;
      ++rejections;
      null_gain *= 0.5;
    }
    if (rejections == 2 || rejections == 6) {
      // Approximate Jacobians (Broyden) may be what stalls: recompute at the current point.
      model_->refreshJacobian();
      ++L.evaluations;
      model_->evaluate(L.x, L.tip, &L.jacobian);
    }
    if (rejections > 12 || mu > 1e6) {
      L.stationary = true;
      break;
    }
  }
  tipError(L.tip, target, L.position_error, L.angle_error);
  return L;
}

IkResult IkSolver::finish(const IkTarget& target, const Local& local, IkResult result) {
  result.x = local.x;
  result.jacobian = local.jacobian;
  result.goal_value = local.goal_value;
  result.tip = local.tip;
  tipError(local.tip, target, result.position_error_mm, result.direction_error_rad);
  return result;
}

IkResult IkSolver::solve(const IkTarget& target) {
  if (warm_valid_) return solveFrom(target, warm_);
  IkResult result;
  Eigen::VectorXd reference = Eigen::VectorXd::Zero(model_->variableCount());
  if (model_->bounds() == VariableBounds::kBox)
    reference = lower_.cwiseMax(Eigen::VectorXd::Zero(lower_.size()));
  return solveFrom(target, reference);
}

IkResult IkSolver::solveFrom(const IkTarget& target, const Eigen::VectorXd& x0) {
  if (x0.size() != model_->variableCount())
    throw std::invalid_argument("IK start has the wrong size");
  if (!target.position_mm.allFinite() ||
      (target.direction && (!target.direction->allFinite() || target.direction->norm() < 1e-12))) {
    IkResult bad;
    bad.message = "the target is not a finite point (and, if given, a non-zero direction)";
    return bad;
  }
  IkResult result;
  int iterations = 0, evaluations = 0, starts = 0;
  bool have_nearest = false;
  Local nearest;
  IkResult nearest_result;
  std::string last_failure;
  for (int s = -1; s < options_.max_starts; ++s) {
    const Eigen::VectorXd start = s < 0 ? x0 : space_.start(s, target);
    ++starts;
    Local local = localSolve(target, start, x0);
    iterations += local.iterations;
    evaluations += local.evaluations;
    if (local.model_failed) {
      last_failure = "the model failed: " + local.message;
      continue;
    }
    IkResult candidate;
    const bool feasible = space_.verify ? space_.verify(local.x, candidate) : true;
    if (!feasible)
      last_failure =
          candidate.report.violation.empty() ? candidate.message : candidate.report.violation;
    if (feasible && space_.verify) {
      // The command as the board gets it (rounded): its tip is the answer's tip.
      local.tip = candidate.tip;
    }
    candidate = finish(target, local, candidate);
    if (trace_) {
      std::fprintf(stderr,
                   "ik start %d: model error %.3g mm, on target %d, stationary %d, feasible %d "
                   "(%s), command error %.3g mm\n",
                   s, local.position_error, local.on_target, local.stationary, feasible,
                   candidate.report.violation.c_str(), candidate.position_error_mm);
    }
    const bool on_target = candidate.position_error_mm <= std::max(options_.position_tolerance_mm,
                                                                   options_.command_tolerance_mm) &&
                           candidate.direction_error_rad <= options_.direction_tolerance_rad;
    if (feasible && local.on_target && !on_target) {
      char text[160];
      std::snprintf(
          text, sizeof text,
          "on target in the model, but the command as rounded for the board lands %.3f mm away",
          candidate.position_error_mm);
      last_failure = text;
    }
    if (feasible && on_target) {
      candidate.status = IkStatus::kOk;
      candidate.warm = s < 0;
      candidate.iterations = iterations;
      candidate.evaluations = evaluations;
      candidate.starts = starts;
      char text[160];
      std::snprintf(text, sizeof text, "solved: error %.2e mm, %d iterations, %d start%s",
                    candidate.position_error_mm, iterations, starts, starts == 1 ? "" : "s");
      candidate.message = text;
      warm_ = candidate.x;
      warm_valid_ = true;
      return candidate;
    }
    if (feasible) {
      const double error = candidate.position_error_mm +
                           options_.direction_weight_mm * candidate.direction_error_rad;
      const double best = nearest_result.position_error_mm +
                          options_.direction_weight_mm * nearest_result.direction_error_rad;
      if (!have_nearest || error < best) {
        have_nearest = true;
        nearest = local;
        nearest_result = candidate;
      }
    }
  }
  char text[400];
  if (have_nearest) {
    result = nearest_result;
    result.status = IkStatus::kUnreachable;
    result.nearest_mm = nearest_result.tip.position_mm;
    result.nearest_distance_mm = nearest_result.position_error_mm;
    const Eigen::Vector3d& t = target.position_mm;
    const Eigen::Vector3d& p = result.nearest_mm;
    if (target.direction) {
      std::snprintf(
          text, sizeof text,
          "target (%.3f, %.3f, %.3f) mm with its direction is unreachable: nearest reachable tip "
          "(%.3f, %.3f, %.3f) mm at %.3f mm, direction off by %.3f deg",
          t.x(), t.y(), t.z(), p.x(), p.y(), p.z(), result.nearest_distance_mm,
          result.direction_error_rad * 180 / kPi);
    } else {
      std::snprintf(text, sizeof text,
                    "target (%.3f, %.3f, %.3f) mm is unreachable: nearest reachable point (%.3f, "
                    "%.3f, %.3f) mm "
                    "at %.3f mm",
                    t.x(), t.y(), t.z(), p.x(), p.y(), p.z(), result.nearest_distance_mm);
    }
  } else {
    result.status = IkStatus::kFailed;
    std::snprintf(text, sizeof text, "no solution found from %d starts (%s)", starts,
                  last_failure.empty() ? "no start converged" : last_failure.c_str());
  }
  result.message = text;
  result.iterations = iterations;
  result.evaluations = evaluations;
  result.starts = starts;
  return result;
}

IkSolver makeBendingSolver(const RobotConfig& robot, std::unique_ptr<TipModel> model,
                           const IkOptions& options) {
  auto constraints = std::make_shared<BendingConstraints>(robot, options.constraints);
  CommandSpace space;
  space.constraints = [constraints](const Eigen::VectorXd& x, double activation,
                                    std::vector<double>& g, std::vector<Eigen::VectorXd>& G) {
    constraints->active(x, activation, g, G);
  };
  const SecondaryGoal goal = options.goal;
  Eigen::VectorXd pull_lo, pull_hi;
  constraints->pullRange(pull_lo, pull_hi);
  space.goal = [constraints, goal, pull_lo, pull_hi](const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& reference,
                                                     Eigen::VectorXd& gradient) {
    if (goal == SecondaryGoal::kClosest) {
      gradient = x - reference;
      return 0.5 * gradient.squaredNorm();
    }
    if (goal == SecondaryGoal::kLeastBending) {
      gradient = x;
      return 0.5 * x.squaredNorm();
    }
    // Mid-range: sum of squared distances of the pulls from their range's middle, in
    // half-ranges; scaled so that its gradient is of the order of the bending's.
    Eigen::VectorXd pulls;
    Eigen::MatrixXd J;
    constraints->pulls(x, pulls, J);
    const Eigen::VectorXd mid = 0.5 * (pull_lo + pull_hi);
    const Eigen::VectorXd half = (0.5 * (pull_hi - pull_lo)).cwiseMax(1e-6);
    const Eigen::VectorXd e = (pulls - mid).cwiseQuotient(half);
    gradient = J.transpose() * e.cwiseQuotient(half);
    return 0.5 * e.squaredNorm();
  };
  const ConstraintOptions rules = options.constraints;
  TipModel* raw = model.get();
  space.verify = [robot, rules, raw](const Eigen::VectorXd& x, IkResult& result) {
    result.pose = poseFromBending(robot, x);
    result.report = checkCommand(robot, result.pose, rules);
    // The tip of the configuration as rounded to float for the command.
    if (!raw->evaluate(bendingFromPose(robot, result.pose), result.tip, nullptr)) {
      result.message = "the model failed on the rounded command: " + raw->message();
      return false;
    }
    return result.report.feasible;
  };
  const unsigned seed = options.seed;
  // Starts near the target from a dense sample of feasible configurations (batch FK), for the
  // minimum-distance problem of unreachable targets and for hard reachable ones; computed
  // once per target, only when the heuristic starts have failed.
  struct Sampled {
    Eigen::Vector3d target = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    std::vector<Eigen::VectorXd> starts;
  };
  auto sampled = std::make_shared<Sampled>();
  space.start = [robot, seed, rules, sampled](int i, const IkTarget& target) {
    const int n = robot.segment_count;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * n);
    const double azimuth = std::atan2(target.position_mm.y(), target.position_mm.x());
    if (i < 4) {
      // Heuristics: every segment bent towards the target's azimuth by a fraction of its
      // range (C shapes).
      const double fraction = 0.15 + 0.25 * i;
      for (int s = 0; s < n; ++s) {
        const double bend = fraction * robot.segments[s].max_bend_rad;
        x[2 * s] = bend * std::cos(azimuth);
        x[2 * s + 1] = bend * std::sin(azimuth);
      }
      return x;
    }
    if (i < 4 + kSampledStarts) {
      if (!(sampled->target == target.position_mm)) {
        sampled->target = target.position_mm;
        sampled->starts = nearestSampledStarts(robot, rules, target.position_mm, seed);
      }
      const size_t k = static_cast<size_t>(i - 4);
      if (k < sampled->starts.size()) return sampled->starts[k];
    }
    std::mt19937 rng(seed + static_cast<unsigned>(i) * 7919u);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int s = 0; s < n; ++s) {
      const double bend = std::sqrt(unit(rng)) * robot.segments[s].max_bend_rad;
      const double direction = 2 * kPi * unit(rng);
      x[2 * s] = bend * std::cos(direction);
      x[2 * s + 1] = bend * std::sin(direction);
    }
    return x;
  };
  return IkSolver(std::move(model), std::move(space), options);
}

}  // namespace endo::host::ik
