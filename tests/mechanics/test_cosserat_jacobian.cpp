// The exact derivatives of the Cosserat solve (dual numbers through the shooting integration,
// then the implicit function theorem on the converged problem) against central finite
// differences of the solve itself: default-like ENDO with gravity, a variant with capstan
// friction and rotated holes on 2 segments, and the tension drive.
#include <gtest/gtest.h>

#include <cmath>

#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/cosserat_model.hpp"
#include "test_robot.hpp"

namespace endo::host::mechanics {
namespace {

using testing::endoLike;
using Jac = Eigen::Matrix<double, 6, Eigen::Dynamic>;

Eigen::Matrix<double, 6, 1> tipOf(const CosseratResult& r) {
  Eigen::Matrix<double, 6, 1> f;
  f << r.frames.tip.translation(), r.frames.tip.linear().col(2);
  return f;
}

// Central differences of the displacement-driven tip, column by column (model tendon order).
Jac differenceJacobian(const CosseratModel& model, const TendonValues& q,
                       const CosseratOptions& options, double h, bool tensions) {
  Jac J(6, model.tendon_count);
  for (int i = 0; i < model.tendon_count; ++i) {
    const CosseratTendon& t = model.tendons[i];
    TendonValues plus = q, minus = q;
    plus(t.segment, t.index) += h;
    minus(t.segment, t.index) -= h;
    const CosseratResult a =
        tensions ? solveTensions(model, plus, options) : solveDisplacements(model, plus, options);
    const CosseratResult b =
        tensions ? solveTensions(model, minus, options) : solveDisplacements(model, minus, options);
    EXPECT_TRUE(a.ok() && b.ok()) << a.message << " / " << b.message;
    J.col(i) = (tipOf(a) - tipOf(b)) / (2 * h);
  }
  return J;
}

// Every column of the exact Jacobian against the differences; slack tendons (clearly slack,
// farther than the step) must have zero columns in both.
void expectMatches(const CosseratModel& model, const TendonValues& q, CosseratOptions options,
                   bool tensions) {
  options.record_samples = false;
  options.moment_tolerance_Nmm = 1e-11;
  options.length_tolerance_mm = 1e-11;
  CosseratOptions exact = options;
  exact.tip_jacobian = true;
  const CosseratResult r =
      tensions ? solveTensions(model, q, exact) : solveDisplacements(model, q, exact);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.tip_jacobian.rows(), 6);
  ASSERT_EQ(r.tip_jacobian.cols(), model.tendon_count);
  const double h = 1e-4;  // mm or N
  const Jac fd = differenceJacobian(model, q, options, h, tensions);
  int slack = 0, taut = 0;
  for (int i = 0; i < model.tendon_count; ++i) {
    const CosseratTendon& t = model.tendons[i];
    const double scale = std::max(1e-3, fd.col(i).norm());
    EXPECT_LT((r.tip_jacobian.col(i) - fd.col(i)).norm(), 2e-4 * scale + 1e-6)
        << "tendon " << t.segment << "," << t.index << "\nexact "
        << r.tip_jacobian.col(i).transpose() << "\nfd    " << fd.col(i).transpose();
    if (!tensions && r.slack_mm(t.segment, t.index) > 10 * h) {
      ++slack;
      EXPECT_EQ(r.tip_jacobian.col(i).norm(), 0.0);
    } else if (r.tip_jacobian.col(i).norm() > 0.0) {
      ++taut;
    }
  }
  // The poses below have both kinds, so the active set is really exercised.
  if (!tensions) {
    EXPECT_GT(slack, 0);
  }
  EXPECT_GT(taut, 0);
}

TEST(CosseratJacobian, DisplacementDriveMatchesDifferencesWithSlackTendons) {
  const CosseratModel model = buildCosseratModel(endoLike());
  TendonValues q;  // pulls in mm: some tendons pulled, their opposites let out (slack)
  q(0, 0) = 1.2;
  q(0, 2) = -0.8;
  q(0, 1) = 0.3;
  q(1, 1) = 0.9;
  q(1, 3) = -0.5;
  q(2, 2) = 0.6;
  q(2, 3) = 0.4;
  q(2, 0) = -1.0;
  expectMatches(model, q, CosseratOptions{}, false);  // gravity on
}

TEST(CosseratJacobian, FrictionAndRotatedHolesOnTwoSegments) {
  RobotDescription d = endoLike(2);
  d.corrections.resize(2);
  for (SegmentCorrection& c : d.corrections) c.tendons.resize(4);
  d.corrections[0].friction_coefficient = 0.2;
  d.corrections[1].friction_coefficient = 0.1;
  d.corrections[1].tendons[1].angle_offset_deg = 8.0;
  d.corrections[0].tendons[0].radial_offset_mm = -0.3;
  const CosseratModel model = buildCosseratModel(d);
  CosseratOptions o;
  o.base_rotation = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()).toRotationMatrix();
  o.tip_force_N = Eigen::Vector3d(0.05, -0.02, 0.0);
  TendonValues q;
  q(0, 1) = 1.0;
  q(0, 3) = -0.6;
  q(1, 0) = 0.8;
  q(1, 1) = 0.2;
  q(1, 2) = -0.7;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 4; ++k) o.tendon_motion_sign(i, k) = q(i, k) >= 0 ? 1.0 : -1.0;
  expectMatches(model, q, o, false);
}

TEST(CosseratJacobian, TensionDriveMatchesDifferences) {
  const CosseratModel model = buildCosseratModel(endoLike());
  TendonValues t;  // every tension positive: central differences need both sides
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k) t(i, k) = 0.1 + 0.05 * k;
  t(0, 0) = 1.5;
  t(0, 1) = 0.7;
  t(1, 1) = 0.9;
  t(2, 2) = 0.5;
  expectMatches(model, t, CosseratOptions{}, true);
}

// Without the option the result carries no Jacobian, and asking for it leaves the shape alone.
TEST(CosseratJacobian, OptionalAndShapeNeutral) {
  const RobotDescription d = endoLike();
  TendonValues q;
  q(1, 0) = 1.0;
  CosseratOptions o;
  const CosseratResult plain = solveDisplacements(d, q, o);
  o.tip_jacobian = true;
  const CosseratResult with = solveDisplacements(d, q, o);
  ASSERT_TRUE(plain.ok() && with.ok());
  EXPECT_EQ(plain.tip_jacobian.cols(), 0);
  EXPECT_EQ(with.tip_jacobian.cols(), 12);
  EXPECT_LT((plain.frames.tip.translation() - with.frames.tip.translation()).norm(), 1e-9);
}

}  // namespace
}  // namespace endo::host::mechanics

namespace endo::host::mechanics {
namespace {

// tip_jacobian_slack_as_taut: a slack tendon's column is the one-sided derivative of pulling it
// once its slack is taken up (same shape), checked by differences from the taken-up point.
TEST(CosseratJacobian, SlackAsTautIsTheDerivativeOfTakingUpTheSlack) {
  const CosseratModel model = buildCosseratModel(endoLike());
  TendonValues q;
  q(0, 0) = 1.2;
  q(0, 2) = -0.8;
  q(1, 1) = 0.9;
  q(2, 3) = 0.4;
  CosseratOptions o;
  o.record_samples = false;
  o.moment_tolerance_Nmm = 1e-11;
  o.length_tolerance_mm = 1e-11;
  CosseratOptions exact = o;
  exact.tip_jacobian = true;
  exact.tip_jacobian_slack_as_taut = true;
  const CosseratResult r = solveDisplacements(model, q, exact);
  ASSERT_TRUE(r.ok()) << r.message;
  int checked = 0;
  for (int i = 0; i < model.tendon_count; ++i) {
    const CosseratTendon& t = model.tendons[i];
    const double slack = r.slack_mm(t.segment, t.index);
    if (slack < 0.05) continue;
    TendonValues up = q, further = q;
    up(t.segment, t.index) += slack;  // just taut: the shape does not change
    const double h = 1e-3;
    further(t.segment, t.index) += slack + h;
    const CosseratResult a = solveDisplacements(model, up, o);
    const CosseratResult b = solveDisplacements(model, further, o);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_LT((a.frames.tip.translation() - r.frames.tip.translation()).norm(), 1e-6);
    const Eigen::Matrix<double, 6, 1> fd = (tipOf(b) - tipOf(a)) / h;
    EXPECT_GT(r.tip_jacobian.col(i).norm(), 0.0);
    // Forward difference: first-order accurate, so a looser bound than the central checks.
    EXPECT_LT((r.tip_jacobian.col(i) - fd).norm(), 2e-2 * fd.norm() + 1e-4)
        << "tendon " << t.segment << "," << t.index << "\nexact "
        << r.tip_jacobian.col(i).transpose() << "\nfd    " << fd.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 2);
}

}  // namespace
}  // namespace endo::host::mechanics
