// Calibration benchmarks: evaluation throughput per model (rows/s) and the fit time for 2,000
// rows per parameter group (constant-curvature model, one start), on synthetic ENDO data.
#include <benchmark/benchmark.h>

#include "../tests/calibration/synthetic.hpp"
#include "endo/host/calibration/evaluation.hpp"
#include "endo/host/calibration/fit.hpp"

namespace {

namespace cal = endo::host::calibration;
using endo::host::ShapeModel;

const endo::host::RobotDescription& nominal() {
  static const endo::host::RobotDescription r = endo::test::endoRobot();
  return r;
}

const cal::Dataset& rows2000() {
  static const cal::Dataset d = [] {
    endo::test::SyntheticSpec spec;
    spec.rows = 2000;
    spec.single_pull_levels = 4;
    return endo::test::syntheticDataset(nominal(),
                                        endo::test::perturbedRobot(nominal(), 3, true, true), spec);
  }();
  return d;
}

void BM_EvaluateRows(benchmark::State& state) {
  const ShapeModel model = static_cast<ShapeModel>(state.range(0));
  const cal::Dataset& data = rows2000();
  // Cosserat: the first 200 rows (each row is a full solve).
  const size_t rows = model == ShapeModel::kCosserat ? 200 : data.rows.size();
  std::vector<endo::host::mechanics::TendonValues> d = cal::commandDisplacements(nominal(), data);
  d.resize(rows);
  for (auto _ : state) {
    benchmark::DoNotOptimize(cal::predictTips(nominal(), model, d));
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * rows));
  state.SetLabel(endo::host::shapeModelName(model));
}
BENCHMARK(BM_EvaluateRows)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_Fit2000Rows(benchmark::State& state, std::vector<std::string> groups) {
  cal::FitOptions options;
  options.groups = std::move(groups);
  options.starts = 1;
  double heldout = 0;
  int iterations = 0;
  for (auto _ : state) {
    const cal::FitReport r = cal::calibrate(nominal(), rows2000(), options);
    iterations = r.iterations;
    state.PauseTiming();
    heldout = cal::evaluateModel(r.calibrated, rows2000(), ShapeModel::kConstantCurvature)
                  .set("heldout")
                  ->offset.rmse_mm;
    state.ResumeTiming();
  }
  state.counters["iterations"] = iterations;
  state.counters["heldout_rmse_mm"] = heldout;
}
BENCHMARK_CAPTURE(BM_Fit2000Rows, zeros, std::vector<std::string>{"zeros"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_Fit2000Rows, angles, std::vector<std::string>{"angles"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_Fit2000Rows, radii, std::vector<std::string>{"radii"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_Fit2000Rows, stiffness, std::vector<std::string>{"stiffness"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_Fit2000Rows, base, std::vector<std::string>{"base"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_Fit2000Rows, marker, std::vector<std::string>{"marker"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_Fit2000Rows, zeros_angles_base_marker,
                  std::vector<std::string>{"zeros", "angles", "base", "marker"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
