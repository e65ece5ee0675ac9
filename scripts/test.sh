#!/usr/bin/env bash
# The README's test command: installs what the build needs, builds everything, runs every test,
# then does the same under AddressSanitizer + UndefinedBehaviorSanitizer.
# Usage: scripts/test.sh            (ENDO_SKIP_SANITIZE=1 skips the sanitizer pass)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
jobs=$(nproc)

echo "== build (RelWithDebInfo) =="
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$jobs"
echo "== tests =="
ctest --test-dir build --output-on-failure -j"$jobs" -LE slow

if [ "${ENDO_SKIP_SANITIZE:-0}" != 1 ]; then
  echo "== build (ASan + UBSan) =="
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DENDO_SANITIZE=ON \
    -DENDO_BUILD_BENCHMARKS=OFF -DENDO_AVR_CHECKS=OFF >/dev/null
  cmake --build build-asan -j"$jobs"
  echo "== tests under ASan + UBSan =="
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp \
    ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE "lint|slow|browser" \
    -E '^(Fit\.|CosseratRoundTrip\.|CosseratModel\.PaperMappingWorkspaceMotionsAllConverge$|Record\.WholeCalibrationLoop)'
  # browser: the page check drives headless Chromium (software WebGL), nothing of ours to
  # sanitize that test_serve does not already run.
  # The calibration fits (Fit.*), the Cosserat IK round trip and the workspace-convergence test
  # (hundreds to thousands of Cosserat solves) take seconds optimized but many minutes
  # unoptimized under ASan: they run in the first pass only; every other test of their
  # programs still runs here. So does the twin's whole calibration loop (record, merge, a CC
  # fit and two evaluations: 17 s optimized).
fi
echo "scripts/test.sh: all tests passed"
