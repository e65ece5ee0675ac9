// Benchmarks of the portable core's mapping chain and of forward kinematics on the host.
// Run: build/bench/bench_kinematics (Release or RelWithDebInfo build).
#include <benchmark/benchmark.h>

#include "endo/core/actuation.h"
#include "endo/core/mapping.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace {

const endo::host::RobotDescription& robot() {
  static const endo::host::RobotDescription r =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  return r;
}

// A pose that changes every iteration, so nothing is computed once and cached.
endo::Pose pose(long i) {
  endo::Pose p = endo::straightPose();
  for (int s = 0; s < 3; ++s) {
    p.theta1_rad[s] = 0.37f * static_cast<float>((i + s) % 17);
    p.theta2_rad[s] = 0.09f * static_cast<float>((i * 7 + s) % 17);
  }
  return p;
}

void BM_PaperMappingToTicks(benchmark::State& state) {
  long i = 0;
  for (auto _ : state) {
    endo::TendonPulls pulls;
    endo::ServoTargets targets;
    endo::paperTendonPulls(robot().core, pose(i++), pulls);
    endo::pullsToServoTargets(robot().core, pulls, targets);
    benchmark::DoNotOptimize(targets);
  }
}
BENCHMARK(BM_PaperMappingToTicks);

void BM_CcMappingToTicks(benchmark::State& state) {
  long i = 0;
  for (auto _ : state) {
    endo::TendonPulls pulls;
    endo::ServoTargets targets;
    endo::ccTendonPulls(robot().core, pose(i++), pulls);
    endo::pullsToServoTargets(robot().core, pulls, targets);
    benchmark::DoNotOptimize(targets);
  }
}
BENCHMARK(BM_CcMappingToTicks);

void BM_TipFrame(benchmark::State& state) {
  long i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(endo::host::tipFrame(robot().core, pose(i++)));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TipFrame);

void BM_AllDiscFrames(benchmark::State& state) {
  long i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(endo::host::forwardKinematics(robot().core, pose(i++)));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AllDiscFrames);

void BM_Workspace1728(benchmark::State& state) {
  endo::host::ExplorationOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(endo::host::exploreWorkspace(robot(), options, nullptr));
  }
  state.SetItemsProcessed(state.iterations() * 1728);
}
BENCHMARK(BM_Workspace1728)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
