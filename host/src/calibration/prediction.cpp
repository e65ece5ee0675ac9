// Tip predictions for calibration: commands -> tendon displacements -> model -> tracker point.
#include "endo/host/calibration/prediction.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/core/mapping.h"
#include "endo/host/mechanics/corrections.hpp"
#include "endo/host/mechanics/pcc.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"

namespace endo::host::calibration {

namespace {
constexpr double kDegToRad = kPi / 180.0;

using mechanics::TendonValues;

using mechanics::segmentCorrection;
using mechanics::tendonCorrection;

// The description a model sees: tendon angle and radial offsets and stiffness scales applied.
// (Zero offsets and compliance act on the displacements, in the models below.)
RobotDescription correctedDescription(const RobotDescription& robot) {
  RobotDescription out = robot;
  for (int s = 0; s < robot.segmentCount(); ++s) {
    SegmentConfig& seg = out.core.segments[s];
    for (int k = 0; k < seg.tendon_count; ++k) {
      const TendonCorrection& c = tendonCorrection(robot, s, k);
      seg.tendons[k].angle_rad += static_cast<float>(c.angle_offset_deg * kDegToRad);
      seg.tendons[k].offset_mm += static_cast<float>(c.radial_offset_mm);
    }
    if (s < static_cast<int>(out.physics.size())) {
      const SegmentCorrection& c = segmentCorrection(robot, s);
      BackboneStiffness& b = out.physics[static_cast<size_t>(s)].backbone;
      b.bending_inertia_mm4 *= c.bending_stiffness_scale;
      b.area_mm2 *= c.axial_stiffness_scale;
      b.polar_inertia_mm4 *= c.torsion_stiffness_scale;
    }
  }
  return out;
}

// Constant curvature from tendon displacements (see the header): unknowns per segment
// x_j = (bend_x_rad, bend_y_rad, shortening_mm), energy 1/2 x' H x with H = diag(EI/Lf,
// EI/Lf, EA/Lf) over the flexible length Lf of the gaps. Tendon (i, k) is shortened along its
// path by a_ik . x = sum_{j <= i} (r cos(beta) bx_j + r sin(beta) by_j + e_j); the servo lets
// it be at most L0 - d (plus its stretch c tau), so a_ik . x + c tau >= d with tension tau >= 0
// and tau (a . x + c tau - d) = 0. The dual in the tensions, max tau'd - 1/2 tau'(A H^-1 A' +
// C) tau over tau >= 0, is solved by projected Gauss-Seidel (Hildreth), warm-started with the
// previous row's tensions: x = H^-1 A' tau.
class DisplacementCc {
 public:
  explicit DisplacementCc(const RobotDescription& corrected, const RobotDescription& robot)
      : robot_(corrected) {
    const int n = corrected.segmentCount();
    dim_ = 3 * n;
    hinv_.assign(static_cast<size_t>(dim_), 0.0);
    for (int j = 0; j < n; ++j) {
      const SegmentConfig& seg = corrected.core.segments[j];
      const double flexible_mm = seg.disc_count * seg.gap_mm;
      const BackboneStiffness& b = corrected.physics[static_cast<size_t>(j)].backbone;
      hinv_[static_cast<size_t>(3 * j)] = flexible_mm / b.bendingStiffness();
      hinv_[static_cast<size_t>(3 * j + 1)] = flexible_mm / b.bendingStiffness();
      hinv_[static_cast<size_t>(3 * j + 2)] = flexible_mm / b.axialStiffness();
    }
    for (int i = 0; i < n; ++i) {
      const SegmentConfig& seg = corrected.core.segments[i];
      for (int k = 0; k < seg.tendon_count; ++k) {
        Row row;
        row.segment = i;
        row.tendon = k;
        row.a.assign(static_cast<size_t>(dim_), 0.0);
        const double r = seg.tendons[k].offset_mm, beta = seg.tendons[k].angle_rad;
        for (int j = 0; j <= i; ++j) {
          row.a[static_cast<size_t>(3 * j)] = r * std::cos(beta);
          row.a[static_cast<size_t>(3 * j + 1)] = r * std::sin(beta);
          row.a[static_cast<size_t>(3 * j + 2)] = 1.0;
        }
        const TendonCorrection& c = tendonCorrection(robot, i, k);
        // A tiny compliance keeps the dual strictly concave when tendons are redundant.
        row.compliance = std::max(c.compliance_mm_per_N, 0.0) + 1e-7;
        row.zero_mm = c.zero_offset_mm;
        double q = row.compliance;
        for (int d = 0; d < dim_; ++d)
          q += row.a[static_cast<size_t>(d)] * row.a[static_cast<size_t>(d)] *
               hinv_[static_cast<size_t>(d)];
        row.q = q;
        rows_.push_back(std::move(row));
      }
    }
    tension_.assign(rows_.size(), 0.0);
    const size_t count = rows_.size();
    qmat_.assign(count * count, 0.0);
    for (size_t i = 0; i < count; ++i)
      for (size_t j = 0; j < count; ++j) {
        double v = i == j ? rows_[i].compliance : 0.0;
        for (int k = 0; k < dim_; ++k) {
          v += rows_[i].a[static_cast<size_t>(k)] * hinv_[static_cast<size_t>(k)] *
               rows_[j].a[static_cast<size_t>(k)];
        }
        qmat_[i * count + j] = v;
      }
  }

  // Solves one row; returns false when the iteration did not settle.
  bool solve(const TendonValues& pulls, Pose& pose, RobotConfig& shape, std::string& message) {
    std::vector<double> x(static_cast<size_t>(dim_), 0.0);
    for (size_t t = 0; t < rows_.size(); ++t) addColumn(x, t, tension_[t]);
    const bool settled = activeSet(pulls, x);
    if (!settled) {
      std::fill(tension_.begin(), tension_.end(), 0.0);  // the next row starts cold
      message = "constant curvature from displacements: the tendon tensions did not settle";
      return false;
    }
    shape = robot_.core;
    pose = straightPose();
    for (int j = 0; j < robot_.segmentCount(); ++j) {
      const double bx = x[static_cast<size_t>(3 * j)], by = x[static_cast<size_t>(3 * j + 1)];
      pose.theta2_rad[j] = static_cast<float>(std::hypot(bx, by));
      pose.theta1_rad[j] = static_cast<float>(std::atan2(by, bx));
      SegmentConfig& seg = shape.segments[j];
      const double shortening =
          std::clamp(x[static_cast<size_t>(3 * j + 2)], 0.0, 0.95 * seg.disc_count * seg.gap_mm);
      seg.gap_mm -= static_cast<float>(shortening / seg.disc_count);
    }
    return true;
  }

  void reset() { std::fill(tension_.begin(), tension_.end(), 0.0); }

 private:
  double demand(const TendonValues& pulls, size_t t) const {
    return pulls(rows_[t].segment, rows_[t].tendon) + rows_[t].zero_mm;
  }
  // The dual min 1/2 tau'Q tau - tau'd over tau >= 0 (Q = A H^-1 A' + C) by Lawson-Hanson's
  // active-set method, started from the previous row's set of taut tendons (usually already
  // the answer: one small solve). Exact up to rounding, so finite differences of whole passes
  // are smooth.
  bool activeSet(const TendonValues& pulls, std::vector<double>& x) {
    const size_t n = rows_.size();
    Eigen::MatrixXd q(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    Eigen::VectorXd d(static_cast<Eigen::Index>(n));
    for (size_t i = 0; i < n; ++i) {
      d(static_cast<Eigen::Index>(i)) = demand(pulls, i);
      for (size_t j = 0; j < n; ++j)
        q(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = q_(i, j);
    }
    std::vector<bool> free(n, false);
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    auto solveFree = [&](Eigen::VectorXd& z) {
      std::vector<Eigen::Index> idx;
      for (size_t i = 0; i < n; ++i)
        if (free[i]) idx.push_back(static_cast<Eigen::Index>(i));
      const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
      Eigen::MatrixXd qf(m, m);
      Eigen::VectorXd df(m);
      for (Eigen::Index i = 0; i < m; ++i) {
        df(i) = d(idx[static_cast<size_t>(i)]);
        for (Eigen::Index j = 0; j < m; ++j)
          qf(i, j) = q(idx[static_cast<size_t>(i)], idx[static_cast<size_t>(j)]);
      }
      const Eigen::VectorXd zf = m ? Eigen::VectorXd(qf.ldlt().solve(df)) : Eigen::VectorXd();
      z = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
      for (Eigen::Index i = 0; i < m; ++i) z(idx[static_cast<size_t>(i)]) = zf(i);
    };
    // Warm start: the previous taut set, if its solution is feasible.
    {
      for (size_t i = 0; i < n; ++i) free[i] = tension_[i] > 0;
      Eigen::VectorXd z;
      solveFree(z);
      bool ok = z.allFinite();
      for (size_t i = 0; i < n && ok; ++i) ok = !free[i] || z(static_cast<Eigen::Index>(i)) > 0;
      if (ok) {
        tau = z;
      } else {
        std::fill(free.begin(), free.end(), false);
      }
    }
    const double tol = 1e-11;
    for (int outer = 0; outer < 4 * static_cast<int>(n) + 10; ++outer) {
      const Eigen::VectorXd w = d - q * tau;
      Eigen::Index best = -1;
      double best_w = tol;
      for (size_t i = 0; i < n; ++i) {
        if (!free[i] && w(static_cast<Eigen::Index>(i)) > best_w) {
          best_w = w(static_cast<Eigen::Index>(i));
          best = static_cast<Eigen::Index>(i);
        }
      }
      if (best < 0) {
        for (size_t i = 0; i < n; ++i) tension_[i] = tau(static_cast<Eigen::Index>(i));
        std::fill(x.begin(), x.end(), 0.0);
        for (size_t t = 0; t < n; ++t) addColumn(x, t, tension_[t]);
        return true;
      }
      free[static_cast<size_t>(best)] = true;
      for (int inner = 0; inner < static_cast<int>(n) + 2; ++inner) {
        Eigen::VectorXd z;
        solveFree(z);
        if (!z.allFinite()) return false;
        double alpha = 1;
        bool feasible = true;
        for (size_t i = 0; i < n; ++i) {
          const Eigen::Index e = static_cast<Eigen::Index>(i);
          if (free[i] && z(e) <= 0) {
            feasible = false;
            alpha = std::min(alpha, tau(e) / (tau(e) - z(e)));
          }
        }
        if (feasible) {
          tau = z;
          break;
        }
        tau += alpha * (z - tau);
        for (size_t i = 0; i < n; ++i) {
          if (free[i] && tau(static_cast<Eigen::Index>(i)) <= 1e-14) {
            free[i] = false;
            tau(static_cast<Eigen::Index>(i)) = 0;
          }
        }
      }
    }
    return false;
  }

  struct Row {
    int segment = 0, tendon = 0;
    std::vector<double> a;
    double compliance = 0, zero_mm = 0, q = 1;
  };
  void addColumn(std::vector<double>& x, size_t t, double tension) const {
    if (tension == 0) return;
    for (int j = 0; j < dim_; ++j) {
      x[static_cast<size_t>(j)] +=
          hinv_[static_cast<size_t>(j)] * rows_[t].a[static_cast<size_t>(j)] * tension;
    }
  }
  const RobotDescription& robot_;
  int dim_ = 0;
  std::vector<double> hinv_;
  std::vector<Row> rows_;
  std::vector<double> tension_;
  std::vector<double> qmat_;  // Q = A H^-1 A' + C, row-major
  double q_(size_t i, size_t j) const { return qmat_[i * rows_.size() + j]; }
};

}  // namespace

TendonValues commandDisplacements(const RobotDescription& robot, const Dataset& data,
                                  const Sample& row) {
  TendonValues out;
  const RobotConfig& core = robot.core;
  if (data.kind == CommandKind::kPose) {
    Pose pose = straightPose();
    for (int s = 0; s < core.segment_count; ++s) {
      pose.theta1_rad[s] = static_cast<float>(row.command[static_cast<size_t>(2 * s)] * kDegToRad);
      pose.theta2_rad[s] =
          static_cast<float>(row.command[static_cast<size_t>(2 * s + 1)] * kDegToRad);
    }
    const Mapping mapping =
        robot.default_mapping == "cc" ? Mapping::kConstantCurvature : Mapping::kPaper;
    TendonPulls pulls{};
    tendonPulls(mapping, core, pose, pulls);
    ServoTargets targets{};
    pullsToServoTargets(core, pulls, targets);
    size_t t = 0;
    for (int s = 0; s < core.segment_count; ++s) {
      for (int k = 0; k < core.segments[s].tendon_count; ++k, ++t) {
        const double angle =
            data.has_readback ? row.readback_deg[t] : targets.servo[s][k].angle_deg;
        out(s, k) =
            servoAngleToPull_mm(core.segments[s].tendons[k].servo, static_cast<float>(angle));
      }
    }
    return out;
  }
  size_t t = 0;
  for (int s = 0; s < core.segment_count; ++s) {
    for (int k = 0; k < core.segments[s].tendon_count; ++k, ++t) {
      if (data.kind == CommandKind::kDisplacement) {
        out(s, k) = row.command[t];
      } else {
        const double angle = data.has_readback ? row.readback_deg[t] : row.command[t];
        out(s, k) =
            servoAngleToPull_mm(core.segments[s].tendons[k].servo, static_cast<float>(angle));
      }
    }
  }
  return out;
}

std::vector<TendonValues> commandDisplacements(const RobotDescription& robot, const Dataset& data) {
  std::vector<TendonValues> out;
  out.reserve(data.rows.size());
  for (const Sample& row : data.rows) out.push_back(commandDisplacements(robot, data, row));
  return out;
}

Eigen::Vector3d rotationVector_deg(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle() / kDegToRad;
}

std::vector<TipPrediction> predictTips(const RobotDescription& robot, ShapeModel model,
                                       const std::vector<TendonValues>& displacements,
                                       const PredictOptions& options, const RowProgress& progress) {
  const RobotDescription corrected = correctedDescription(robot);
  std::vector<TipPrediction> out(displacements.size());
  DisplacementCc cc(corrected, robot);
  // Cosserat: the mechanics' own predictor applies every correction (hole offsets, stiffness
  // scales, zero offsets, stretch, pretension, friction with the rows' motion history) and
  // the robot file's gravity direction (CosseratModel::mounting) to the uncorrected robot;
  // giving it `corrected` or a pre-rotated gravity would apply them twice.
  std::optional<mechanics::TipPredictor> cosserat;
  if (model == ShapeModel::kCosserat) {
    mechanics::TipPredictorOptions popt;
    popt.cosserat = options.cosserat;
    if (!options.gravity) popt.cosserat.gravity_mps2.setZero();
    cosserat.emplace(robot, ShapeModel::kCosserat, popt);
  }
  for (size_t r = 0; r < displacements.size(); ++r) {
    TipPrediction& p = out[r];
    Frame tip = Frame::Identity();
    if (cosserat) {
      const mechanics::TipPrediction result = cosserat->predictFromDisplacements(displacements[r]);
      p.ok = result.ok();
      if (!p.ok) {
        p.message = std::string(mechanics::solveStatusName(result.status)) + ": " + result.message;
      }
      tip = result.tip;
    } else {
      Pose pose{};
      RobotConfig shape{};
      p.ok = cc.solve(displacements[r], pose, shape, p.message);
      if (p.ok) {
        tip = model == ShapeModel::kConstantCurvature ? tipFrame(shape, pose)
                                                      : mechanics::pccTipFrame(shape, pose);
      }
    }
    if (p.ok) {
      const Frame tracked = mechanics::trackerFrame(robot, tip);
      p.point_mm = tracked.translation();
      p.axis = tracked.linear().col(2);
    }
    if (progress) progress(r + 1, displacements.size());
  }
  return out;
}

}  // namespace endo::host::calibration
