// The IK models: analytic Jacobians against central differences, the bending chart, and the
// batch tip positions against the frame-by-frame FK.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "endo/host/ik/tip_model.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/pcc.hpp"
#include "endo_like_robot.hpp"

namespace endo::host::ik {
namespace {

Pose randomPose(std::mt19937& rng, int segments, double max_bend) {
  std::uniform_real_distribution<double> unit(0, 1);
  Pose pose = straightPose();
  for (int i = 0; i < segments; ++i) {
    pose.theta1_rad[i] = static_cast<float>(6.283185307 * unit(rng));
    pose.theta2_rad[i] = static_cast<float>(max_bend * unit(rng));
  }
  return pose;
}

TEST(TipModel, TipMatchesFrameByFrameKinematics) {
  const RobotConfig robot = test::endoLikeRobot();
  std::mt19937 rng(3);
  for (int t = 0; t < 200; ++t) {
    const Pose pose = randomPose(rng, 3, 1.6);
    const TipState cc = kinematicTip(robot, pose, false, nullptr);
    const Frame frame = tipFrame(robot, pose);
    EXPECT_LT((cc.position_mm - frame.translation()).norm(), 1e-4);  // float pose rounding
    EXPECT_LT((cc.axis - frame.linear().col(2)).norm(), 1e-6);
    const TipState pcc = kinematicTip(robot, pose, true, nullptr);
    const Frame pcc_frame = mechanics::pccTipFrame(robot, pose);
    EXPECT_LT((pcc.position_mm - pcc_frame.translation()).norm(), 1e-4);
    EXPECT_LT((pcc.axis - pcc_frame.linear().col(2)).norm(), 1e-6);
  }
}

// Central differences in the bending chart, including the straight (singular) pose.
void expectJacobianMatchesDifferences(bool pcc, const Eigen::VectorXd& x) {
  const RobotConfig robot = test::endoLikeRobot();
  auto model = pcc ? makePiecewiseConstantCurvatureModel(robot) : makeConstantCurvatureModel(robot);
  TipState tip;
  TipJacobian J;
  ASSERT_TRUE(model->evaluate(x, tip, &J));
  const double h = 1e-6;
  for (int v = 0; v < x.size(); ++v) {
    Eigen::VectorXd xp = x, xm = x;
    xp[v] += h;
    xm[v] -= h;
    TipState tp, tm;
    model->evaluate(xp, tp, nullptr);
    model->evaluate(xm, tm, nullptr);
    const Eigen::Vector3d dp = (tp.position_mm - tm.position_mm) / (2 * h);
    const Eigen::Vector3d da = (tp.axis - tm.axis) / (2 * h);
    EXPECT_LT((J.block<3, 1>(0, v) - dp).norm(), 1e-5 * (1 + dp.norm())) << "variable " << v;
    EXPECT_LT((J.block<3, 1>(3, v) - da).norm(), 1e-6 * (1 + da.norm())) << "variable " << v;
  }
}

TEST(TipModel, AnalyticJacobianMatchesDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> bend(-1.1, 1.1);
  for (int t = 0; t < 20; ++t) {
    Eigen::VectorXd x(6);
    for (int v = 0; v < 6; ++v) x[v] = bend(rng);
    expectJacobianMatchesDifferences(false, x);
    expectJacobianMatchesDifferences(true, x);
  }
}

TEST(TipModel, JacobianAtTheStraightPoseIsFullRank) {
  // The (theta1, theta2) chart loses rank at theta2 = 0; the bending chart does not.
  expectJacobianMatchesDifferences(false, Eigen::VectorXd::Zero(6));
  expectJacobianMatchesDifferences(true, Eigen::VectorXd::Zero(6));
  const RobotConfig robot = test::endoLikeRobot();
  TipJacobian J;
  kinematicTip(robot, straightPose(), false, &J);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J.topRows<3>());
  EXPECT_GT(svd.singularValues()[1], 10.0);  // bending moves the tip sideways, mm per rad
}

TEST(TipModel, BendingChartRoundTrip) {
  const RobotConfig robot = test::endoLikeRobot();
  std::mt19937 rng(11);
  for (int t = 0; t < 100; ++t) {
    const Pose pose = randomPose(rng, 3, 1.5);
    const Pose back = poseFromBending(robot, bendingFromPose(robot, pose));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(back.theta2_rad[i], pose.theta2_rad[i], 1e-6);
      if (pose.theta2_rad[i] > 1e-3) {
        EXPECT_NEAR(back.theta1_rad[i], pose.theta1_rad[i], 1e-5);
      }
    }
  }
  // A straight segment keeps the previous direction.
  Pose previous = straightPose();
  previous.theta1_rad[1] = 2.0f;
  const Pose straight = poseFromBending(robot, Eigen::VectorXd::Zero(6), &previous);
  EXPECT_FLOAT_EQ(straight.theta1_rad[1], 2.0f);
  EXPECT_FLOAT_EQ(straight.theta2_rad[1], 0.0f);
}

TEST(BatchKinematics, TipPositionsMatchTipFrame) {
  for (int segments : {1, 2, 3, 6}) {
    const RobotConfig robot = test::endoLikeRobot(segments);
    std::mt19937 rng(static_cast<unsigned>(segments));
    std::vector<Pose> poses;
    for (int t = 0; t < 500; ++t) poses.push_back(randomPose(rng, segments, 3.1));
    // Beyond pi, theta1 far outside [0, 2 pi), negative bends and exactly straight.
    poses[0] = straightPose();
    poses[1].theta2_rad[0] = 3.6f;
    poses[2].theta1_rad[0] = -40.0f;
    poses[3].theta2_rad[0] = -0.7f;
    std::vector<double> xyz(3 * poses.size());
    tipPositions(robot, poses.data(), poses.size(), xyz.data());
    for (size_t k = 0; k < poses.size(); ++k) {
      const Eigen::Vector3d p = tipFrame(robot, poses[k]).translation();
      EXPECT_LT((Eigen::Vector3d(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]) - p).norm(), 1e-9)
          << "pose " << k << " of " << segments << " segments";
    }
  }
}

}  // namespace
}  // namespace endo::host::ik
