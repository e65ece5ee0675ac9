#include "endo/host/ik/cosserat_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "endo/host/workspace.hpp"

namespace endo::host::ik {

namespace mech = mechanics;

namespace {

int tendonTotal(const RobotConfig& robot) {
  int n = 0;
  for (int i = 0; i < robot.segment_count; ++i) n += robot.segments[i].tendon_count;
  return n;
}

// Clamped pulls a servo really makes for the asked pulls (float clamp to its reachable range).
TendonPulls achievedPulls(const RobotConfig& robot, const TendonPulls& asked) {
  TendonPulls out = asked;
  for (int i = 0; i < robot.segment_count; ++i) {
    for (int k = 0; k < robot.segments[i].tendon_count; ++k) {
      const ServoConfig& s = robot.segments[i].tendons[k].servo;
      const float a = servoAngleToPull_mm(s, s.min_angle_deg),
                  b = servoAngleToPull_mm(s, s.max_angle_deg);
      out.pull_mm[i][k] = std::clamp(asked.pull_mm[i][k], std::min(a, b), std::max(a, b));
    }
  }
  return out;
}

// The pulls of the servo commands as the board makes them (angles of the rounded pulses).
TendonPulls boardPulls(const RobotConfig& robot, const ServoTargets& servos) {
  TendonPulls out{};
  for (int i = 0; i < robot.segment_count; ++i)
    for (int k = 0; k < robot.segments[i].tendon_count; ++k)
      out.pull_mm[i][k] =
          servoAngleToPull_mm(robot.segments[i].tendons[k].servo, servos.servo[i][k].angle_deg);
  return out;
}

/// Shared machinery: a rod solve per evaluation, warm-started from the last one; the Jacobian
/// exact, d tip / d pulls from the rod solve itself (CosseratOptions::tip_jacobian: dual
/// numbers and the implicit function theorem, on the active set of taut tendons), times
/// d pulls / d x of the command space.
class CosseratModelBase : public TipModel {
 public:
  CosseratModelBase(const RobotDescription& robot, const mech::CosseratOptions& options)
      : robot_(robot), options_(options) {
    options_.record_samples = false;
  }
  bool evaluate(const Eigen::VectorXd& x, TipState& tip, TipJacobian* jacobian) override {
    options_.tip_jacobian = jacobian != nullptr;
    // Slack tendons get the column of taking up their slack: with the active-set Jacobian
    // (zero columns) a tendon that went slack, e.g. under the backbone's compression, is a
    // direction the solver cannot see, and it stalls on the kink.
    options_.tip_jacobian_slack_as_taut = slackAsTaut();
    last_x_ = x;
    last_ = mech::solveDisplacements(robot_, pullsOf(x), options_, &warm_);
    if (!last_.ok()) {
      message_ = std::string("Cosserat solve ") + mech::solveStatusName(last_.status) + ": " +
                 last_.message;
      return false;
    }
    tip.position_mm = last_.frames.tip.translation();
    tip.axis = last_.frames.tip.linear().col(2);
    if (jacobian) *jacobian = chain(x, last_.tip_jacobian);
    return true;
  }
  std::string message() const override { return message_; }
  std::string name() const override { return "cosserat"; }
  /// The last rod solve (for reports).
  const mech::CosseratResult& lastResult() const { return last_; }

 protected:
  virtual TendonPulls pullsOf(const Eigen::VectorXd& x) const = 0;
  /// Whether slack tendons get the column of taking up their slack (see evaluate()).
  virtual bool slackAsTaut() const { return true; }
  /// d tip / d x from d tip / d pulls (6 x tendons, segment by segment).
  virtual TipJacobian chain(const Eigen::VectorXd& x, const TipJacobian& by_pull) const = 0;

  RobotDescription robot_;
  mech::CosseratOptions options_;
  Eigen::VectorXd last_x_;
  mech::CosseratWarmStart warm_;
  mech::CosseratResult last_;
  std::string message_;
};

class ConfigurationModel : public CosseratModelBase {
 public:
  ConfigurationModel(const RobotDescription& robot, Mapping mapping,
                     const mech::CosseratOptions& options)
      : CosseratModelBase(robot, options), mapping_(mapping) {}
  int variableCount() const override { return 2 * robot_.segmentCount(); }
  VariableBounds bounds() const override { return VariableBounds::kBendingDisc; }
  Eigen::VectorXd lower() const override { return Eigen::VectorXd::Zero(variableCount()); }
  Eigen::VectorXd upper() const override {
    Eigen::VectorXd u(variableCount());
    for (int i = 0; i < robot_.segmentCount(); ++i)
      u[2 * i] = u[2 * i + 1] = robot_.core.segments[i].max_bend_rad;
    return u;
  }

 protected:
  TendonPulls pullsOf(const Eigen::VectorXd& x) const override {
    TendonPulls asked{};
    tendonPulls(mapping_, robot_.core, poseFromBending(robot_.core, x), asked);
    return achievedPulls(robot_.core, asked);
  }
  // d pulls / d x of the mapping (float arithmetic of the core, clamped at the servo limits)
  // by central differences: cheap (no rod solve) and accurate enough with a
  // 1e-2 rad step (the step of the former difference Jacobian: the paper mapping is only
  // piecewise smooth, and a wider step sees across its seams); a clamped pull has a zero
  // derivative.
  // Measured on 8 targets: with the paper mapping's compounded pulls the one-sided columns
  // mislead (2 of 8 solved against 8 of 8 with the CC mapping); the active set is used there.
  bool slackAsTaut() const override { return mapping_ != Mapping::kPaper; }
  TipJacobian chain(const Eigen::VectorXd& x, const TipJacobian& by_pull) const override {
    const double h = 1e-2;
    Eigen::MatrixXd dq(by_pull.cols(), x.size());
    for (int v = 0; v < x.size(); ++v) {
      Eigen::VectorXd plus = x, minus = x;
      plus[v] += h;
      minus[v] -= h;
      dq.col(v) =
          (flattenPulls(robot_.core, pullsOf(plus)) - flattenPulls(robot_.core, pullsOf(minus))) /
          (2 * h);
    }
    return by_pull * dq;
  }

 private:
  Mapping mapping_;
};

class DisplacementModel : public CosseratModelBase {
 public:
  DisplacementModel(const RobotDescription& robot, const mech::CosseratOptions& options)
      : CosseratModelBase(robot, options) {
    const int n = tendonTotal(robot.core);
    lo_.resize(n);
    hi_.resize(n);
    int row = 0;
    for (int i = 0; i < robot.segmentCount(); ++i) {
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k, ++row) {
        const ServoConfig& s = robot.core.segments[i].tendons[k].servo;
        const double a = servoAngleToPull_mm(s, s.min_angle_deg),
                     b = servoAngleToPull_mm(s, s.max_angle_deg);
        lo_[row] = std::min(a, b);
        hi_[row] = std::max(a, b);
      }
    }
  }
  int variableCount() const override { return static_cast<int>(lo_.size()); }
  VariableBounds bounds() const override { return VariableBounds::kBox; }
  Eigen::VectorXd lower() const override { return lo_; }
  Eigen::VectorXd upper() const override { return hi_; }

 protected:
  TendonPulls pullsOf(const Eigen::VectorXd& x) const override {
    return unflattenPulls(robot_.core, x);
  }
  TipJacobian chain(const Eigen::VectorXd&, const TipJacobian& by_pull) const override {
    return by_pull;
  }
  bool slackAsTaut() const override { return true; }
  // Takes up the slack of slack tendons (less 0.1 um, so the rod stays off the kink of the
  // complementarity, within the servo range): the tip does not move, and the Jacobian's
  // one-sided columns now hold from the first micrometre of pull.
  void equivalent(Eigen::VectorXd& x) override {
    if (!last_.ok() || last_x_.size() != x.size() || last_x_ != x) return;
    int row = 0;
    for (int i = 0; i < robot_.segmentCount(); ++i) {
      for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k, ++row) {
        const double slack = last_.slack_mm(i, k);
        if (slack > 1e-4) x[row] = std::min(hi_[row], x[row] + slack - 1e-4);
      }
    }
  }

 private:
  Eigen::VectorXd lo_, hi_;
};

// Lowest point of the predicted backbone (disc top faces), mm.
double lowestPredictedZ(const mech::CosseratResult& result) {
  double z = 0;
  for (const mech::BackboneSample& s : result.samples) z = std::min(z, s.position_mm.z());
  return z;
}

}  // namespace

mech::CosseratOptions ikCosseratOptions() { return workspaceCosseratOptions(); }

Eigen::VectorXd flattenPulls(const RobotConfig& robot, const TendonPulls& pulls) {
  Eigen::VectorXd x(tendonTotal(robot));
  int row = 0;
  for (int i = 0; i < robot.segment_count; ++i)
    for (int k = 0; k < robot.segments[i].tendon_count; ++k) x[row++] = pulls.pull_mm[i][k];
  return x;
}

TendonPulls unflattenPulls(const RobotConfig& robot, const Eigen::VectorXd& x) {
  TendonPulls pulls{};
  int row = 0;
  for (int i = 0; i < robot.segment_count; ++i)
    for (int k = 0; k < robot.segments[i].tendon_count; ++k)
      pulls.pull_mm[i][k] = static_cast<float>(x[row++]);
  return pulls;
}

std::unique_ptr<TipModel> makeCosseratConfigurationModel(const RobotDescription& robot,
                                                         Mapping mapping,
                                                         const mech::CosseratOptions& options) {
  return std::make_unique<ConfigurationModel>(robot, mapping, options);
}

std::unique_ptr<TipModel> makeCosseratDisplacementModel(const RobotDescription& robot,
                                                        const mech::CosseratOptions& options) {
  return std::make_unique<DisplacementModel>(robot, options);
}

IkSolver makeCosseratSolver(const RobotDescription& robot, CosseratCommand command,
                            const mech::CosseratOptions& cosserat, IkOptions options) {
  options.direction_tolerance_rad = std::max(options.direction_tolerance_rad, 2e-3);
  options.max_starts = std::min(options.max_starts, 6);
  options.max_iterations = std::max(options.max_iterations, 100);
  // Cold starts: the constant-curvature answer for the same target (cheap, usually close).
  IkOptions cc_options = options;
  cc_options.position_tolerance_mm = 1e-3;
  auto cc = std::make_shared<IkSolver>(
      makeBendingSolver(robot.core, makeConstantCurvatureModel(robot.core), cc_options));
  mech::CosseratOptions verify_options = cosserat;
  verify_options.record_samples = true;
  const RobotConfig core = robot.core;
  const Mapping mapping = options.constraints.mapping;
  if (command == CosseratCommand::kConfiguration) {
    IkSolver base =
        makeBendingSolver(core, makeCosseratConfigurationModel(robot, mapping, cosserat), options);
    CommandSpace space = base.space();
    const auto bending_start = space.start;
    space.start = [cc, bending_start](int i, const IkTarget& target) {
      if (i == 0) {
        cc->reset();
        const IkResult r = cc->solve(target);
        if (r.ok() || r.status == IkStatus::kUnreachable) return r.x;
      }
      return bending_start(i, target);
    };
    const ConstraintOptions rules = options.constraints;
    space.verify = [robot, rules, verify_options](const Eigen::VectorXd& x, IkResult& result) {
      result.pose = poseFromBending(robot.core, x);
      result.report = checkCommand(robot.core, result.pose, rules);
      const mech::CosseratResult rod = mech::solveDisplacements(
          robot, boardPulls(robot.core, result.report.servos), verify_options);
      if (!rod.ok()) {
        result.message = std::string("Cosserat solve of the command failed: ") + rod.message;
        return false;
      }
      result.tip.position_mm = rod.frames.tip.translation();
      result.tip.axis = rod.frames.tip.linear().col(2);
      const double z = lowestPredictedZ(rod);
      if (rules.base_plane && z < -kBasePlaneTolerance_mm && result.report.feasible) {
        result.report.feasible = false;
        result.report.violation = "the predicted backbone dips below the base plane";
      }
      result.report.min_z_mm = std::min(result.report.min_z_mm, z);
      return result.report.feasible;
    };
    return IkSolver(base.releaseModel(), std::move(space), options);
  }
  // Displacements: box-bounded pulls; goals on the pulls themselves.
  CommandSpace space;
  auto model = makeCosseratDisplacementModel(robot, cosserat);
  const Eigen::VectorXd lo = model->lower(), hi = model->upper();
  const SecondaryGoal goal = options.goal;
  space.goal = [goal, lo, hi](const Eigen::VectorXd& x, const Eigen::VectorXd& reference,
                              Eigen::VectorXd& gradient) {
    const Eigen::VectorXd half = (0.5 * (hi - lo)).cwiseMax(1e-6);
    Eigen::VectorXd e;
    if (goal == SecondaryGoal::kClosest) {
      e = x - reference;
    } else if (goal == SecondaryGoal::kLeastBending) {
      e = x.cwiseMax(0.0);  // least pull: tendons paid out cost nothing
    } else {
      e = (x - 0.5 * (lo + hi)).cwiseQuotient(half);
      gradient = e.cwiseQuotient(half);
      return 0.5 * e.squaredNorm();
    }
    // Pulls in mm are ~5x the bending in rad: scale the gradient to a comparable step.
    gradient = 0.2 * e;
    return 0.5 * e.squaredNorm();
  };
  // Cold starts: the slack tendons make the pull space flat in many directions, so start from
  // the commands of configuration-space Cosserat IK (constant-curvature mapping, then the
  // robot's), which lands on target far more often, then from constant-curvature IK.
  IkOptions configuration_options = options;
  configuration_options.constraints.mapping = Mapping::kConstantCurvature;
  auto configuration = std::make_shared<IkSolver>(
      makeCosseratSolver(robot, CosseratCommand::kConfiguration, cosserat, configuration_options));
  space.start = [cc, configuration, core, mapping, lo, hi](int i, const IkTarget& target) {
    if (i == 0) {
      configuration->reset();
      const IkResult r = configuration->solve(target);
      if (r.ok() || r.status == IkStatus::kUnreachable) {
        return flattenPulls(core, boardPulls(core, r.report.servos)).cwiseMax(lo).cwiseMin(hi);
      }
    }
    cc->reset();
    IkResult r = cc->solve(target);
    Eigen::VectorXd x = r.x;
    if (i > 2 || !(r.ok() || r.status == IkStatus::kUnreachable))
      x = Eigen::VectorXd::Zero(2 * core.segment_count);
    TendonPulls pulls{};
    tendonPulls(i % 2 == 1 ? Mapping::kConstantCurvature : mapping, core, poseFromBending(core, x),
                pulls);
    return flattenPulls(core, pulls).cwiseMax(lo).cwiseMin(hi);
  };
  const bool base_plane = options.constraints.base_plane;
  space.verify = [robot, verify_options, base_plane](const Eigen::VectorXd& x, IkResult& result) {
    result.report = ConstraintReport{};
    result.report.pulls = unflattenPulls(robot.core, x);
    pullsToServoTargets(robot.core, result.report.pulls, result.report.servos);
    result.report.over_limit = result.report.servos.clamped_count;  // bounds: rounding only
    const mech::CosseratResult rod = mech::solveDisplacements(
        robot, boardPulls(robot.core, result.report.servos), verify_options);
    if (!rod.ok()) {
      result.message = std::string("Cosserat solve of the command failed: ") + rod.message;
      return false;
    }
    result.tip.position_mm = rod.frames.tip.translation();
    result.tip.axis = rod.frames.tip.linear().col(2);
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
        result.report.slack += rod.slack_mm(i, k) > 0.05 ? 1 : 0;
    result.report.min_z_mm = lowestPredictedZ(rod);
    if (base_plane && result.report.min_z_mm < -kBasePlaneTolerance_mm) {
      result.report.feasible = false;
      result.report.violation = "the predicted backbone dips below the base plane";
    }
    return result.report.feasible;
  };
  return IkSolver(std::move(model), std::move(space), options);
}

}  // namespace endo::host::ik
