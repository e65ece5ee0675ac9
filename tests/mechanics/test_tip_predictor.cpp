// The predictor API, constant curvature from displacements, and the tracker placement: every
// expected value is computed here from the CC mapping's formula or by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "endo/core/mapping.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cc_inverse.hpp"
#include "endo/host/mechanics/corrections.hpp"
#include "endo/host/mechanics/pcc.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"
#include "test_robot.hpp"

namespace endo::host::mechanics {
namespace {

using testing::endoLike;
using Vec3 = Eigen::Vector3d;

// Exact CC pulls in double precision: q_ik = r_k sum_{j<=i} theta2_j cos(theta1_j - beta_k).
TendonValues exactCcPulls(const RobotDescription& d, const Pose& pose) {
  TendonValues q;
  for (int i = 0; i < d.core.segment_count; ++i) {
    for (int k = 0; k < d.core.segments[i].tendon_count; ++k) {
      const double r = correctedTendonOffset_mm(d, i, k);
      const double beta = correctedTendonAngle_rad(d, i, k);
      for (int j = 0; j <= i; ++j) {
        q(i, k) += r * pose.theta2_rad[j] * std::cos(pose.theta1_rad[j] - beta);
      }
    }
  }
  return q;
}

double angleDiff(double a, double b) { return std::remainder(a - b, 2 * M_PI); }

TEST(CcInverse, RecoversRandomPosesFromExactPulls) {
  const RobotDescription d = endoLike(3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dir(0, 2 * M_PI), bend(0.05, M_PI / 2);
  for (int n = 0; n < 200; ++n) {
    Pose pose = straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = static_cast<float>(dir(rng));
      pose.theta2_rad[i] = static_cast<float>(bend(rng));
    }
    const CcInverse inv = ccPoseFromDisplacements(d, exactCcPulls(d, pose));
    EXPECT_LT(inv.residual_mm, 1e-6);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(inv.pose.theta2_rad[i], pose.theta2_rad[i], 1e-5);
      EXPECT_NEAR(angleDiff(inv.pose.theta1_rad[i], pose.theta1_rad[i]), 0.0, 1e-4);
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(inv.slack_mm(i, k), 0.0, 1e-5);
    }
  }
}

TEST(CcInverse, RecoversTheCoreMappingWithinItsMicrometres) {
  const RobotDescription d = endoLike(3);
  Pose pose = straightPose();
  pose.theta1_rad[0] = 0.3f, pose.theta2_rad[0] = 0.9f;
  pose.theta1_rad[1] = 2.0f, pose.theta2_rad[1] = 0.4f;
  pose.theta1_rad[2] = 4.0f, pose.theta2_rad[2] = 1.2f;
  TendonPulls pulls{};
  ASSERT_EQ(ccTendonPulls(d.core, pose, pulls), MappingStatus::kOk);
  const CcInverse inv = ccPoseFromDisplacements(d, fromPulls(pulls));
  // The integer mapping rounds to micrometres: 1 um / 5.5 mm ~ 2e-4 rad.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(inv.pose.theta2_rad[i], pose.theta2_rad[i], 1e-3);
    EXPECT_NEAR(angleDiff(inv.pose.theta1_rad[i], pose.theta1_rad[i]), 0.0, 2e-3);
  }
  const Frame a = tipFrame(d.core, inv.pose), b = tipFrame(d.core, pose);
  EXPECT_LT((a.translation() - b.translation()).norm(), 0.05);
}

TEST(CcInverse, SlackAndInconsistentPullsByHand) {
  const RobotDescription d = endoLike(1);
  const double r = 5.5, q = 2.0;
  // Tendon 0 pulled, opposite tendon 2 let out by the same amount: exact CC, theta2 = q / r.
  TendonValues v;
  v(0, 0) = q, v(0, 2) = -q;
  CcInverse inv = ccPoseFromDisplacements(d, v);
  EXPECT_NEAR(inv.pose.theta2_rad[0], q / r, 1e-6);
  EXPECT_NEAR(inv.pose.theta1_rad[0], 0.0, 1e-6);
  EXPECT_NEAR(inv.residual_mm, 0.0, 1e-6);
  // Let out further (and the side tendons by 1 mm): the same bend, those tendons slack.
  v(0, 2) = -2 * q, v(0, 1) = -1, v(0, 3) = -1;
  inv = ccPoseFromDisplacements(d, v);
  EXPECT_NEAR(inv.pose.theta2_rad[0], q / r, 1e-6);
  EXPECT_NEAR(inv.slack_mm(0, 2), q, 1e-6);
  EXPECT_NEAR(inv.slack_mm(0, 1), 1.0, 1e-6);
  EXPECT_NEAR(inv.slack_mm(0, 0), 0.0, 1e-9);
  // Opposite tendon held at zero: no CC shape serves both; least squares splits the difference
  // (theta2 = q / 2r) and reports the q / 2 the bend could not serve.
  v = TendonValues{};
  v(0, 0) = q;
  inv = ccPoseFromDisplacements(d, v);
  EXPECT_NEAR(inv.pose.theta2_rad[0], q / (2 * r), 1e-6);
  EXPECT_NEAR(inv.residual_mm, q / 2, 1e-6);
  // Nothing pulled, everything let out: straight, all slack.
  for (int k = 0; k < 4; ++k) v(0, k) = -0.5;
  inv = ccPoseFromDisplacements(d, v);
  EXPECT_EQ(inv.pose.theta2_rad[0], 0.0f);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(inv.slack_mm(0, k), 0.5, 1e-9);
}

TEST(CcInverse, DistalSegmentStaysStraightWhenItsTendonsFollowTheProximalBend) {
  const RobotDescription d = endoLike(2);
  Pose pose = straightPose();
  pose.theta1_rad[0] = 1.0f, pose.theta2_rad[0] = 0.8f;
  const TendonValues q = exactCcPulls(d, pose);  // segment 1's tendons follow segment 0
  const CcInverse inv = ccPoseFromDisplacements(d, q);
  EXPECT_NEAR(inv.pose.theta2_rad[1], 0.0, 1e-6);
  EXPECT_NEAR(inv.pose.theta2_rad[0], 0.8, 1e-6);
}

TEST(CcInverse, CorrectionsShiftTheRecoveredPose) {
  RobotDescription d = endoLike(1);
  Pose pose = straightPose();
  pose.theta1_rad[0] = 0.5f, pose.theta2_rad[0] = 1.0f;
  const TendonValues nominal = exactCcPulls(d, pose);
  d.corrections.resize(1);
  d.corrections[0].tendons.resize(4);
  // Holes really 10 deg further round: the same pulls mean a bend 10 deg further round.
  for (auto& t : d.corrections[0].tendons) t.angle_offset_deg = 10;
  CcInverse inv = ccPoseFromDisplacements(d, nominal);
  EXPECT_NEAR(inv.pose.theta1_rad[0], 0.5 + 10 * M_PI / 180, 1e-5);
  EXPECT_NEAR(inv.pose.theta2_rad[0], 1.0, 1e-5);
  // Holes 0.5 mm further out: the same pulls bend less, by r / (r + 0.5).
  for (auto& t : d.corrections[0].tendons) t.angle_offset_deg = 0, t.radial_offset_mm = 0.5;
  inv = ccPoseFromDisplacements(d, nominal);
  EXPECT_NEAR(inv.pose.theta2_rad[0], 5.5 / 6.0, 1e-5);
  // A zero offset z adds to every command: commanding q - z gives the nominal pose.
  for (auto& t : d.corrections[0].tendons) t.radial_offset_mm = 0, t.zero_offset_mm = 0.3;
  TendonValues shifted = nominal;
  for (int k = 0; k < 4; ++k) shifted(0, k) -= 0.3;
  inv = ccPoseFromDisplacements(d, shifted);
  EXPECT_NEAR(inv.pose.theta2_rad[0], 1.0, 1e-5);
  EXPECT_NEAR(inv.pose.theta1_rad[0], 0.5, 1e-5);
}

TEST(TipPredictor, CcAndPccMatchTheirForwardKinematics) {
  const RobotDescription d = endoLike(3);
  Pose pose = straightPose();
  pose.theta1_rad[0] = 0.2f, pose.theta2_rad[0] = 0.7f;
  pose.theta1_rad[2] = 3.0f, pose.theta2_rad[2] = 1.1f;
  TipPredictorOptions o;
  o.record_shape = true;
  TipPredictor cc(d, ShapeModel::kConstantCurvature, o),
      pcc(d, ShapeModel::kPiecewiseConstantCurvature, o);
  const TipPrediction a = cc.predictFromPose(pose, Mapping::kConstantCurvature);
  const TipPrediction b = pcc.predictFromPose(pose, Mapping::kConstantCurvature);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_TRUE(b.ok()) << b.message;
  EXPECT_LT((a.tip.translation() - tipFrame(d.core, pose).translation()).norm(), 0.05);
  EXPECT_LT((b.tip.translation() - pccTipFrame(d.core, pose).translation()).norm(), 0.05);
  EXPECT_EQ(a.shape.discs.size(), 15u);
  EXPECT_EQ(b.shape.discs.size(), 15u);
  EXPECT_GT((a.tip.translation() - b.tip.translation()).norm(), 0.5);  // the models differ
}

TEST(TipPredictor, CosseratEqualsTheSolverAndWarmStarts) {
  const RobotDescription d = endoLike(2);
  TendonValues q;
  q(0, 1) = 1.5, q(1, 0) = 2.0;
  TipPredictor p(d, ShapeModel::kCosserat);
  const TipPrediction a = p.predictFromDisplacements(q);
  ASSERT_TRUE(a.ok()) << a.message;
  CosseratOptions o;
  o.record_samples = false;
  o.tendon_motion_sign = p.motionSign();
  const CosseratResult r = solveDisplacements(d, q, o);
  ASSERT_TRUE(r.ok());
  EXPECT_LT((a.tip.translation() - r.frames.tip.translation()).norm(), 1e-7);
  EXPECT_NEAR(a.tensions_N(1, 0), r.tensions_N(1, 0), 1e-7);
  // The same row again is warm: no more work than one check.
  const TipPrediction b = p.predictFromDisplacements(q);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b.iterations, 0);
  EXPECT_LT((a.tip.translation() - b.tip.translation()).norm(), 1e-9);
}

TEST(TipPredictor, CarriesTheSignOfEachTendonsLastMotion) {
  TipPredictor p(endoLike(1), ShapeModel::kConstantCurvature);
  TendonValues q;
  q(0, 0) = 1.0;
  ASSERT_TRUE(p.predictFromDisplacements(q).ok());
  EXPECT_EQ(p.motionSign()(0, 0), 1.0);
  EXPECT_EQ(p.motionSign()(0, 1), 0.0);  // never moved
  q(0, 0) = 0.5, q(0, 1) = -0.2;
  ASSERT_TRUE(p.predictFromDisplacements(q).ok());
  EXPECT_EQ(p.motionSign()(0, 0), -1.0);
  EXPECT_EQ(p.motionSign()(0, 1), -1.0);
  ASSERT_TRUE(p.predictFromDisplacements(q).ok());  // held: keeps its side
  EXPECT_EQ(p.motionSign()(0, 0), -1.0);
  p.reset();
  EXPECT_EQ(p.motionSign()(0, 0), 0.0);
}

TEST(TipPredictor, RefusesBadInput) {
  RobotDescription d = endoLike(1);
  TendonValues q;
  q(0, 2) = std::nan("");
  TipPredictor p(d, ShapeModel::kConstantCurvature);
  TipPrediction r = p.predictFromDisplacements(q);
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("displacements_mm[0][2]"), std::string::npos) << r.message;
  d.corrections.resize(1);
  d.corrections[0].tendons.resize(3);  // 4 tendons
  TipPredictor bad(d, ShapeModel::kPiecewiseConstantCurvature);
  r = bad.predictFromDisplacements(TendonValues{});
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("segments[0].model"), std::string::npos) << r.message;
}

TEST(TrackerPoint, AppliesMarkerOffsetThenBasePose) {
  RobotDescription d = endoLike(1);
  Frame tip = Frame::Identity();
  tip.translation() = Vec3(0, 0, 50);
  // Default placement: the tip itself.
  EXPECT_LT((trackerPoint(d, tip) - Vec3(0, 0, 50)).norm(), 1e-12);
  // Tip turned 90 deg about +Y: its z axis is the base's +X, so a 10 mm marker along tip z
  // sits at (10, 0, 50) in the base frame.
  tip.linear() = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix();
  d.tracker.marker_offset_mm[2] = 10;
  EXPECT_LT((trackerPoint(d, tip) - Vec3(10, 0, 50)).norm(), 1e-12);
  // Base turned 90 deg about the tracker's +Z and moved to (100, 0, 0): base +X is tracker +Y.
  d.tracker.base_rotation_deg[2] = 90;
  d.tracker.base_position_mm[0] = 100;
  EXPECT_LT((trackerPoint(d, tip) - Vec3(100, 10, 50)).norm(), 1e-12);
  // The rotation vector is axis * angle: 120 deg about (1,1,1) cycles the axes x -> y -> z.
  d.tracker = TrackerPlacement{};
  for (double& c : d.tracker.base_rotation_deg) c = 120 / std::sqrt(3.0);
  EXPECT_LT((trackerBaseRotation(d.tracker) * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-12);
}

}  // namespace
}  // namespace endo::host::mechanics
