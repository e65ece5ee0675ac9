// Benchmarks of inverse kinematics and of the batch FK under it (figures in docs/ik.md).
// Run: build/bench/bench_ik (Release or RelWithDebInfo build).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "endo/host/ik/ik.hpp"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"

namespace {

namespace ik = endo::host::ik;

const endo::host::RobotDescription& robot() {
  static const endo::host::RobotDescription r =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  return r;
}

// Tips of feasible random configurations (paper mapping rules), reproducible.
std::vector<Eigen::Vector3d> reachableTargets(int count) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> unit(0, 1);
  ik::ConstraintOptions rules;
  std::vector<Eigen::Vector3d> targets;
  while (static_cast<int>(targets.size()) < count) {
    endo::Pose pose = endo::straightPose();
    for (int s = 0; s < 3; ++s) {
      pose.theta1_rad[s] = static_cast<float>(6.283185307 * unit(rng));
      pose.theta2_rad[s] = static_cast<float>(robot().core.segments[s].max_bend_rad * unit(rng));
    }
    if (!ik::checkCommand(robot().core, pose, rules).feasible) continue;
    targets.push_back(endo::host::tipFrame(robot().core, pose).translation());
  }
  return targets;
}

// A circle of radius 30 mm at height 120 mm, one point per 0.5 mm (a 50 Hz path at 25 mm/s).
Eigen::Vector3d circlePoint(long i) {
  const double a = 0.5 / 30.0 * static_cast<double>(i);
  return {30 * std::cos(a), 30 * std::sin(a), 120};
}

void BM_TipPositionsBatch(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<endo::Pose> poses(4096, endo::straightPose());
  for (endo::Pose& p : poses)
    for (int s = 0; s < 3; ++s) {
      p.theta1_rad[s] = 6.283f * unit(rng);
      p.theta2_rad[s] = 1.57f * unit(rng);
    }
  std::vector<double> xyz(3 * poses.size());
  for (auto _ : state) {
    endo::host::tipPositions(robot().core, poses.data(), poses.size(), xyz.data());
    benchmark::DoNotOptimize(xyz.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(poses.size()));
}
BENCHMARK(BM_TipPositionsBatch);

void BM_CcIkWarmAlongPath(benchmark::State& state) {
  ik::IkOptions options;
  ik::IkSolver solver =
      ik::makeBendingSolver(robot().core, ik::makeConstantCurvatureModel(robot().core), options);
  long i = 0, failed = 0;
  solver.solve({circlePoint(0), std::nullopt});
  for (auto _ : state) {
    const ik::IkResult r = solver.solve({circlePoint(++i), std::nullopt});
    failed += r.ok() ? 0 : 1;
  }
  state.counters["failed"] = static_cast<double>(failed);
}
BENCHMARK(BM_CcIkWarmAlongPath)->Unit(benchmark::kMicrosecond);

void BM_CcIkCold(benchmark::State& state) {
  static const std::vector<Eigen::Vector3d> targets = reachableTargets(500);
  ik::IkOptions options;
  ik::IkSolver solver =
      ik::makeBendingSolver(robot().core, ik::makeConstantCurvatureModel(robot().core), options);
  size_t i = 0;
  long failed = 0;
  for (auto _ : state) {
    solver.reset();
    const ik::IkResult r = solver.solve({targets[i++ % targets.size()], std::nullopt});
    failed += r.ok() ? 0 : 1;
  }
  state.counters["failed"] = static_cast<double>(failed);
}
BENCHMARK(BM_CcIkCold)->Unit(benchmark::kMicrosecond);

void BM_CosseratIkWarmAlongPath(benchmark::State& state) {
  ik::IkOptions options;
  options.constraints.mapping = endo::Mapping::kConstantCurvature;
  ik::IkSolver solver = ik::makeSolver(robot(), endo::host::ShapeModel::kCosserat,
                                       ik::CosseratCommand::kConfiguration, options);
  long i = 0, failed = 0;
  solver.solve({circlePoint(0), std::nullopt});
  for (auto _ : state) {
    const ik::IkResult r = solver.solve({circlePoint(++i), std::nullopt});
    failed += r.ok() ? 0 : 1;
  }
  state.counters["failed"] = static_cast<double>(failed);
}
BENCHMARK(BM_CosseratIkWarmAlongPath)->Unit(benchmark::kMicrosecond)->Iterations(200);

// Compensation: the Cosserat-predicted tip (gravity on) of commands from CC IK against those
// from Cosserat IK, for the same reachable targets.
void BM_CompensationError(benchmark::State& state) {
  const std::vector<Eigen::Vector3d> all = reachableTargets(40);
  ik::IkOptions options;
  options.constraints.mapping = endo::Mapping::kConstantCurvature;
  const auto rod = ik::ikCosseratOptions();
  for (auto _ : state) {
    ik::IkSolver cc =
        ik::makeBendingSolver(robot().core, ik::makeConstantCurvatureModel(robot().core), options);
    ik::IkSolver cosserat = ik::makeSolver(robot(), endo::host::ShapeModel::kCosserat,
                                           ik::CosseratCommand::kConfiguration, options);
    double cc_sum = 0, cosserat_sum = 0, cc_max = 0, cosserat_max = 0;
    int compared = 0, failed = 0;
    for (const Eigen::Vector3d& t : all) {
      cc.reset();
      cosserat.reset();
      const ik::IkResult a = cc.solve({t, std::nullopt});
      const ik::IkResult b = cosserat.solve({t, std::nullopt});
      if (!a.ok() || !b.ok()) {
        failed += b.ok() ? 0 : 1;
        continue;
      }
      endo::TendonPulls made{};
      for (int s = 0; s < 3; ++s)
        for (int k = 0; k < 4; ++k)
          made.pull_mm[s][k] = endo::servoAngleToPull_mm(robot().core.segments[s].tendons[k].servo,
                                                         a.report.servos.servo[s][k].angle_deg);
      const auto predicted = endo::host::mechanics::solveDisplacements(robot(), made, rod);
      if (!predicted.ok()) continue;
      const double e_cc = (predicted.frames.tip.translation() - t).norm();
      cc_sum += e_cc;
      cc_max = std::max(cc_max, e_cc);
      cosserat_sum += b.position_error_mm;
      cosserat_max = std::max(cosserat_max, b.position_error_mm);
      ++compared;
    }
    state.counters["targets"] = compared;
    state.counters["cosserat_failed"] = failed;
    state.counters["cc_ik_mean_mm"] = compared ? cc_sum / compared : 0;
    state.counters["cc_ik_max_mm"] = cc_max;
    state.counters["cosserat_ik_mean_mm"] = compared ? cosserat_sum / compared : 0;
    state.counters["cosserat_ik_max_mm"] = cosserat_max;
  }
}
BENCHMARK(BM_CompensationError)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
