// Cosserat statics timings for the default 3-segment ENDO (robots/endo.toml), issue 5:
// cold and warm solves per configuration, and the paper's 1728-motion workspace with gravity
// (per segment theta1 in {0, 90, 180, 270} deg x theta2 in {30, 60, 90} deg), each pose turned
// into tendon displacements by the constant-curvature mapping and solved displacement-driven,
// warm-started along the sweep. Targets (one core): <= 1 ms per warm solve, workspace < 2 s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/host/mechanics/cc_inverse.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/pcc.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"
#include "endo/host/robot_description.hpp"

namespace {

using endo::host::RobotDescription;
using namespace endo::host::mechanics;

const RobotDescription& robot() {
  static const RobotDescription d =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  return d;
}

// The paper's exploration order: segment 0 slowest, segment 2 fastest.
std::vector<endo::TendonPulls> workspacePulls() {
  std::vector<endo::TendonPulls> out;
  const RobotDescription& d = robot();
  const double theta1[] = {0, 90, 180, 270};
  const double theta2[] = {30, 60, 90};
  std::vector<std::pair<double, double>> per_segment;
  for (double t1 : theta1) {
    for (double t2 : theta2) per_segment.emplace_back(t1 * M_PI / 180, t2 * M_PI / 180);
  }
  for (const auto& a : per_segment) {
    for (const auto& b : per_segment) {
      for (const auto& c : per_segment) {
        endo::Pose pose = endo::straightPose();
        const std::pair<double, double> seg[3] = {a, b, c};
        for (int i = 0; i < 3; ++i) {
          pose.theta1_rad[i] = static_cast<float>(seg[i].first);
          pose.theta2_rad[i] = static_cast<float>(seg[i].second);
        }
        endo::TendonPulls pulls{};
        if (endo::ccTendonPulls(d.core, pose, pulls) != endo::MappingStatus::kOk) std::abort();
        out.push_back(pulls);
      }
    }
  }
  return out;
}

CosseratOptions fastOptions() {
  CosseratOptions o;  // gravity on, along -Z with the spine pointing up
  o.record_samples = false;
  return o;
}

void report(benchmark::State& state, long solves, long failures, long integrations, long iterations,
            long jacobians = 0) {
  state.counters["fd_jacobians/solve"] = static_cast<double>(jacobians) / solves;
  state.counters["solves"] = static_cast<double>(solves);
  state.counters["failures"] = static_cast<double>(failures);
  state.counters["integrations/solve"] = static_cast<double>(integrations) / solves;
  state.counters["newton_iters/solve"] = static_cast<double>(iterations) / solves;
  state.counters["time/solve"] = benchmark::Counter(
      static_cast<double>(solves), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Tension drive, one configuration, no warm start.
void BM_TensionsCold(benchmark::State& state) {
  TendonValues t;
  t(0, 0) = 1.5;
  t(0, 1) = 0.8;
  t(1, 2) = 1.0;
  t(2, 1) = 0.6;
  long n = 0, fail = 0, integ = 0, iters = 0, jac = 0;
  for (auto _ : state) {
    CosseratResult r = solveTensions(robot(), t, fastOptions());
    benchmark::DoNotOptimize(r.frames.tip);
    ++n;
    fail += !r.ok();
    integ += r.integrations;
    iters += r.iterations;
    jac += r.jacobians;
  }
  report(state, n, fail, integ, iters, jac);
}
BENCHMARK(BM_TensionsCold)->Unit(benchmark::kMicrosecond);

// Tension drive along a slowly varying tension sequence, warm-started.
void BM_TensionsWarm(benchmark::State& state) {
  CosseratWarmStart warm;
  long n = 0, fail = 0, integ = 0, iters = 0, jac = 0;
  for (auto _ : state) {
    TendonValues t;
    const double phase = 0.05 * static_cast<double>(n % 200);
    t(0, 0) = 1.0 + 0.5 * std::sin(phase);
    t(0, 1) = 1.0 + 0.5 * std::cos(phase);
    t(1, 2) = 0.8;
    t(2, 1) = 0.5 + 0.3 * std::sin(2 * phase);
    CosseratResult r = solveTensions(robot(), t, fastOptions(), &warm);
    benchmark::DoNotOptimize(r.frames.tip);
    ++n;
    fail += !r.ok();
    integ += r.integrations;
    iters += r.iterations;
    jac += r.jacobians;
  }
  report(state, n, fail, integ, iters, jac);
}
BENCHMARK(BM_TensionsWarm)->Unit(benchmark::kMicrosecond);

// Displacement drive, cold, cycling through the workspace poses.
void BM_DisplacementsCold(benchmark::State& state) {
  const std::vector<endo::TendonPulls> poses = workspacePulls();
  long n = 0, fail = 0, integ = 0, iters = 0, jac = 0;
  for (auto _ : state) {
    CosseratResult r = solveDisplacements(robot(), poses[(n * 37) % poses.size()], fastOptions());
    benchmark::DoNotOptimize(r.frames.tip);
    ++n;
    fail += !r.ok();
    integ += r.integrations;
    iters += r.iterations;
    jac += r.jacobians;
  }
  report(state, n, fail, integ, iters, jac);
}
BENCHMARK(BM_DisplacementsCold)->Unit(benchmark::kMicrosecond);

// Displacement drive, warm, along a smooth trajectory (theta2 of every segment sweeping
// 0 -> 90 deg in 1 deg steps and back, theta1 turning slowly): the servo-control use case.
void BM_DisplacementsWarmTrajectory(benchmark::State& state) {
  CosseratWarmStart warm;
  long n = 0, fail = 0, integ = 0, iters = 0, jac = 0;
  for (auto _ : state) {
    const double k = static_cast<double>(n % 180);
    const double theta2 = (k < 90 ? k : 180 - k) * M_PI / 180;
    endo::Pose pose = endo::straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = static_cast<float>(0.3 * i + 0.01 * static_cast<double>(n % 600));
      pose.theta2_rad[i] = static_cast<float>(theta2);
    }
    endo::TendonPulls pulls{};
    if (endo::ccTendonPulls(robot().core, pose, pulls) != endo::MappingStatus::kOk) std::abort();
    CosseratResult r = solveDisplacements(robot(), pulls, fastOptions(), &warm);
    benchmark::DoNotOptimize(r.frames.tip);
    ++n;
    fail += !r.ok();
    integ += r.integrations;
    iters += r.iterations;
    jac += r.jacobians;
  }
  report(state, n, fail, integ, iters, jac);
}
BENCHMARK(BM_DisplacementsWarmTrajectory)->Unit(benchmark::kMicrosecond);

// The paper's 1728-motion workspace with gravity, warm-started along the sequence. One
// benchmark iteration is the whole sweep (time per iteration = workspace time). Argument:
// RK4 steps per gap (2 = default, tip error 2e-4 mm; 1: 4e-3 mm, see docs/mechanics.md).
void BM_Workspace1728(benchmark::State& state) {
  const std::vector<endo::TendonPulls> poses = workspacePulls();
  CosseratOptions o = fastOptions();
  o.steps_per_gap = static_cast<int>(state.range(0));
  long n = 0, fail = 0, integ = 0, iters = 0, jac = 0;
  for (auto _ : state) {
    CosseratWarmStart warm;
    for (const endo::TendonPulls& p : poses) {
      CosseratResult r = solveDisplacements(robot(), p, o, &warm);
      benchmark::DoNotOptimize(r.frames.tip);
      ++n;
      fail += !r.ok();
      integ += r.integrations;
      iters += r.iterations;
      jac += r.jacobians;
    }
  }
  report(state, n, fail, integ, iters, jac);
}
BENCHMARK(BM_Workspace1728)->Unit(benchmark::kMillisecond)->Iterations(3)->Arg(2)->Arg(1);

// For scale: the per-gap piecewise-constant-curvature tip frame (the Cosserat model's
// inextensible, gravity-free limit) over the same 1728 poses.
void BM_PccWorkspace1728(benchmark::State& state) {
  std::vector<endo::Pose> poses;
  const double theta1[] = {0, 90, 180, 270};
  const double theta2[] = {30, 60, 90};
  for (int n = 0; n < 1728; ++n) {
    endo::Pose pose = endo::straightPose();
    int code = n;
    for (int i = 2; i >= 0; --i) {
      const int c = code % 12;
      code /= 12;
      pose.theta1_rad[i] = static_cast<float>(theta1[c / 3] * M_PI / 180);
      pose.theta2_rad[i] = static_cast<float>(theta2[c % 3] * M_PI / 180);
    }
    poses.push_back(pose);
  }
  for (auto _ : state) {
    for (const endo::Pose& p : poses) {
      endo::host::Frame tip = pccTipFrame(robot().core, p);
      benchmark::DoNotOptimize(tip);
    }
  }
  state.counters["time/pose"] = benchmark::Counter(
      1728.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PccWorkspace1728)->Unit(benchmark::kMicrosecond);

// Constant curvature from tendon displacements (the calibration's fast baseline), over the
// workspace's CC pulls.
void BM_CcFromDisplacements(benchmark::State& state) {
  const std::vector<endo::TendonPulls> poses = workspacePulls();
  std::vector<TendonValues> values;
  for (const endo::TendonPulls& p : poses) values.push_back(fromPulls(p));
  size_t n = 0;
  for (auto _ : state) {
    CcInverse inv = ccPoseFromDisplacements(robot(), values[n++ % values.size()]);
    benchmark::DoNotOptimize(inv.pose);
  }
}
BENCHMARK(BM_CcFromDisplacements)->Unit(benchmark::kMicrosecond);

// The predictor along the same smooth trajectory as BM_DisplacementsWarmTrajectory (its
// CosseratModel is built once, not per solve).
void BM_PredictorCosseratTrajectory(benchmark::State& state) {
  TipPredictorOptions options;
  options.cosserat = fastOptions();
  TipPredictor predictor(robot(), endo::host::ShapeModel::kCosserat, options);
  long n = 0, fail = 0;
  for (auto _ : state) {
    const double k = static_cast<double>(n % 180);
    const double theta2 = (k < 90 ? k : 180 - k) * M_PI / 180;
    endo::Pose pose = endo::straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = static_cast<float>(0.3 * i + 0.01 * static_cast<double>(n % 600));
      pose.theta2_rad[i] = static_cast<float>(theta2);
    }
    TipPrediction p = predictor.predictFromPose(pose, endo::Mapping::kConstantCurvature);
    benchmark::DoNotOptimize(p.tip);
    ++n;
    fail += !p.ok();
  }
  state.counters["failures"] = static_cast<double>(fail);
}
BENCHMARK(BM_PredictorCosseratTrajectory)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
