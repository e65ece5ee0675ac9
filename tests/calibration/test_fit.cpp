// Recovery of known parameters from synthetic data, and the identifiability report.
#include <gtest/gtest.h>

#include <cmath>

#include "endo/host/calibration/evaluation.hpp"
#include "endo/host/calibration/fit.hpp"
#include "synthetic.hpp"

namespace endo::host::calibration {
namespace {

using test::SyntheticSpec;

// Every determined parameter within 4 standard errors (+ a floor for tiny SEs) of the truth,
// and the held-out error at the noise floor (sigma * sqrt(3) for 3-D Gaussian noise).
void expectRecovered(const RobotDescription& truth, const FitReport& report, const Dataset& data,
                     double noise_mm) {
  ASSERT_TRUE(report.converged) << report.message;
  int checked = 0;
  for (const ParameterEstimate& e : report.estimates) {
    if (!e.determined) continue;
    const double want = e.parameter.get(truth);
    EXPECT_NEAR(e.value, want, 4 * e.std_error + 1e-3) << e.parameter.name << " SE " << e.std_error;
    ++checked;
  }
  EXPECT_GT(checked, 0);
  const ModelScore after = evaluateModel(report.calibrated, data, report.model);
  const SetScore* held = after.set("heldout");
  ASSERT_NE(held, nullptr);
  EXPECT_EQ(held->failed, 0);
  EXPECT_LT(held->offset.rmse_mm, 1.3 * noise_mm * std::sqrt(3.0));
  EXPECT_LT(held->raw.rmse_mm, 1.3 * noise_mm * std::sqrt(3.0) + 0.2);
}

TEST(Fit, RecoversZerosAndPlacementOnEndo) {
  const RobotDescription nominal = test::endoRobot();
  const RobotDescription truth = test::perturbedRobot(nominal, 3, true, false);
  SyntheticSpec spec;
  spec.rows = 300;
  const Dataset data = test::syntheticDataset(nominal, truth, spec);
  const ModelScore before = evaluateModel(nominal, data, ShapeModel::kConstantCurvature);
  FitOptions options;
  options.groups = {"zeros", "base", "marker"};
  const FitReport report = calibrate(nominal, data, options);
  expectRecovered(truth, report, data, spec.noise_mm);
  EXPECT_GT(before.set("heldout")->raw.rmse_mm, 50.0);  // the placement alone is far off
}

TEST(Fit, RecoversAnglesOnRotatedHolesRobotWithFirstStep) {
  const RobotDescription nominal = test::rotatedHolesRobot();
  const RobotDescription truth = test::perturbedRobot(nominal, 5, false, true);
  SyntheticSpec spec;
  spec.rows = 360;
  spec.single_pull_levels = 4;
  const Dataset data = test::syntheticDataset(nominal, truth, spec);
  FitOptions options;
  options.groups = {"angles", "base", "marker"};
  const FitReport report = calibrate(nominal, data, options);
  expectRecovered(truth, report, data, spec.noise_mm);
}

TEST(Fit, RecoversZerosOnTwoSegmentThreeTendonRobot) {
  const RobotDescription nominal = test::twoSegmentRobot();
  const RobotDescription truth = test::perturbedRobot(nominal, 9, true, false);
  SyntheticSpec spec;
  spec.rows = 300;
  spec.noise_mm = 0.3;
  const Dataset data = test::syntheticDataset(nominal, truth, spec);
  FitOptions options;
  options.groups = {"zeros", "base", "marker"};
  const FitReport report = calibrate(nominal, data, options);
  expectRecovered(truth, report, data, spec.noise_mm);
}

TEST(Fit, ReportsWhatTheDataCannotDetermine) {
  // Straight-only data: no bends, so tendon angles cannot be seen.
  const RobotDescription nominal = test::endoRobot();
  SyntheticSpec spec;
  spec.rows = 60;
  spec.max_bend_fraction = 0.0;
  const Dataset data = test::syntheticDataset(nominal, nominal, spec);
  FitOptions options;
  options.groups = {"angles"};
  options.starts = 1;
  const FitReport report = calibrate(nominal, data, options);
  EXPECT_EQ(report.undetermined.size(), report.estimates.size());
  for (const ParameterEstimate& e : report.estimates)
    EXPECT_FALSE(e.determined) << e.parameter.name;
  ASSERT_FALSE(report.undetermined.empty());
  EXPECT_NE(report.undetermined[0].find("three directions"), std::string::npos)
      << report.undetermined[0];
}

TEST(Fit, RobustLossIgnoresOutliers) {
  const RobotDescription nominal = test::endoRobot();
  const RobotDescription truth = test::perturbedRobot(nominal, 11, true, false);
  SyntheticSpec spec;
  spec.rows = 300;
  Dataset data = test::syntheticDataset(nominal, truth, spec);
  // Tracker glitches: 5 % of the training rows 40 mm off.
  int spoiled = 0;
  for (size_t i = 0; i < data.rows.size(); i += 20) {
    if (data.rows[i].split != Split::kTrain) continue;
    data.rows[i].tip_mm += Eigen::Vector3d(40, -30, 25);
    ++spoiled;
  }
  ASSERT_GT(spoiled, 5);
  FitOptions options;
  options.groups = {"zeros", "base", "marker"};
  options.loss = "cauchy";
  const FitReport report = calibrate(nominal, data, options);
  ASSERT_TRUE(report.converged) << report.message;
  for (const ParameterEstimate& e : report.estimates) {
    if (e.parameter.group == "zeros" && e.determined) {
      EXPECT_NEAR(e.value, e.parameter.get(truth), 0.3) << e.parameter.name;
    }
  }
}

TEST(Fit, UnknownAndModelOnlyGroupsAreRefused) {
  const RobotDescription robot = test::endoRobot();
  EXPECT_THROW(parameterRegistry(robot, ShapeModel::kConstantCurvature, {"zeroes"}),
               std::invalid_argument);
  EXPECT_THROW(parameterRegistry(robot, ShapeModel::kConstantCurvature, {"gravity"}),
               std::invalid_argument);
  EXPECT_EQ(parameterRegistry(robot, ShapeModel::kCosserat, {"gravity"}).size(), 2u);
  EXPECT_EQ(parameterRegistry(robot, ShapeModel::kConstantCurvature, {"zeros", "base"}).size(),
            12u + 6u);
}

TEST(Evaluation, KabschRecoversAKnownTransform) {
  std::vector<Eigen::Vector3d> from, to;
  const Eigen::Matrix3d r = rotationFromVector_deg({10, -20, 30});
  const Eigen::Vector3d t(5, 6, -7);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p(std::sin(i), std::cos(3 * i) * 10, i * 0.5);
    from.push_back(p);
    to.push_back(r * p + t);
  }
  const RigidTransform fit = fitRigid(from, to);
  EXPECT_LT((fit.rotation - r).norm(), 1e-9);
  EXPECT_LT((fit.translation - t).norm(), 1e-9);
  EXPECT_LT((rotationVector_deg(r) - Eigen::Vector3d(10, -20, 30)).norm(), 1e-9);
}

TEST(Evaluation, StatisticsAndFailuresAreCounted) {
  const ErrorStats s = errorStats({3, 1, 2, 4});
  EXPECT_DOUBLE_EQ(s.median_mm, 2.5);
  EXPECT_DOUBLE_EQ(s.max_mm, 4);
  EXPECT_DOUBLE_EQ(s.rmse_mm, std::sqrt(30.0 / 4));
  const RobotDescription robot = test::endoRobot();
  SyntheticSpec spec;
  spec.rows = 40;
  const Dataset data = test::syntheticDataset(robot, robot, spec);
  std::vector<TipPrediction> pred =
      predictTips(robot, ShapeModel::kConstantCurvature, commandDisplacements(robot, data));
  pred[3].ok = false;
  pred[3].message = "forced";
  const ModelScore score = scorePredictions(robot, data, ShapeModel::kConstantCurvature, pred);
  EXPECT_EQ(score.set("all")->failed, 1);
  EXPECT_EQ(score.set("all")->raw.count, 39);
  EXPECT_LT(score.set("all")->offset.rmse_mm, 0.6);
}

}  // namespace
}  // namespace endo::host::calibration
