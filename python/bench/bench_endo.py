#!/usr/bin/env python3
"""Timings of the endo module (docs/python.md, "Benchmarks"): call overhead per FK, batched FK
and mapping throughput, and Cosserat solve times from Python next to the C++ benchmark
(build/bench/bench_mechanics) on the same inputs.

    PYTHONPATH=build/python /usr/bin/python3 python/bench/bench_endo.py [--cxx build/bench/bench_mechanics]

Everything runs on one thread (the figures are per core).
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

import endo


def best_of(fn, repeat=5, number=1):
    """Best wall time of `number` calls, over `repeat` rounds, in seconds per call."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def workspace_pulls(robot):
    """The 1728 CC-mapped pulls bench_mechanics' BM_DisplacementsCold cycles through."""
    per_segment = [(t1, t2) for t1 in (0, 90, 180, 270) for t2 in (30, 60, 90)]
    t1 = np.array([[a[0], b[0], c[0]] for a in per_segment for b in per_segment for c in per_segment])
    t2 = np.array([[a[1], b[1], c[1]] for a in per_segment for b in per_segment for c in per_segment])
    return robot.tendon_pulls(t1, t2, mapping="cc")


def python_figures(robot):
    rows = []
    t1, t2 = [0.0, 90.0, 180.0], [30.0, 30.0, 30.0]
    per = best_of(lambda: robot.fk(t1, t2), number=2000)
    rows.append(("fk, one configuration, 15 disc frames (call overhead incl.)", per * 1e6, "us/call"))
    per = best_of(lambda: robot.tip_positions(t1, t2), number=5000)
    rows.append(("tip_positions, one configuration (call overhead)", per * 1e6, "us/call"))
    per = best_of(lambda: robot.servo_commands(t1, t2), number=2000)
    rows.append(("servo_commands, one configuration", per * 1e6, "us/call"))

    rng = np.random.default_rng(0)
    n = 1_000_000
    b1 = rng.uniform(0, 360, (n, 3))
    b2 = rng.uniform(0, 90, (n, 3))
    per = best_of(lambda: robot.tip_positions(b1, b2), repeat=3)
    rows.append((f"tip_positions, {n:,} configurations", per, "s"))
    per = best_of(lambda: robot.tip_frames(b1, b2), repeat=3)
    rows.append((f"tip_frames (cc), {n:,} configurations", per, "s"))
    m = 100_000
    per = best_of(lambda: robot.fk(b1[:m], b2[:m]), repeat=3)
    rows.append((f"fk with every disc frame, {m:,} configurations", per, "s"))
    per = best_of(lambda: robot.servo_commands(b1, b2, mapping="paper"), repeat=3)
    rows.append((f"servo_commands (paper mapping to ticks), {n:,} configurations", per, "s"))
    per = best_of(lambda: robot.servo_commands(b1, b2, mapping="cc"), repeat=3)
    rows.append((f"servo_commands (cc mapping to ticks), {n:,} configurations", per, "s"))
    return rows


def cosserat_figures(robot):
    """Per-solve times from Python, the same inputs and options as bench_mechanics."""
    out = {}
    tensions = np.zeros((3, 4))
    tensions[0, 0], tensions[0, 1], tensions[1, 2], tensions[2, 1] = 1.5, 0.8, 1.0, 0.6
    per = best_of(
        lambda: robot.solve_cosserat(tensions_N=tensions, record_samples=False), number=200
    )
    out["BM_TensionsCold"] = per * 1e6
    pulls = workspace_pulls(robot)
    order = [(k * 37) % len(pulls) for k in range(300)]

    def cold():
        for k in order:
            robot.solve_cosserat(displacements_mm=pulls[k], record_samples=False)

    out["BM_DisplacementsCold"] = best_of(cold, repeat=3) / len(order) * 1e6
    # Warm trajectory, as BM_DisplacementsWarmTrajectory: theta2 of every segment 0 -> 90 -> 0
    # deg in 1 deg steps, theta1 turning slowly; one Python call per solve.
    k = np.arange(600)
    th2 = np.where(k % 180 < 90, k % 180, 180 - k % 180).astype(float)
    th1 = np.degrees(np.stack([0.3 * i + 0.01 * (k % 600) for i in range(3)], axis=1))
    traj = robot.tendon_pulls(th1, np.stack([th2] * 3, axis=1), mapping="cc")

    def warm_calls():
        warm = endo.CosseratWarmStart()
        for row in traj:
            robot.solve_cosserat(displacements_mm=row, warm=warm, record_samples=False)

    out["BM_DisplacementsWarmTrajectory"] = best_of(warm_calls, repeat=3) / len(traj) * 1e6
    seq = best_of(lambda: robot.solve_cosserat_sequence(traj), repeat=3) / len(traj) * 1e6
    out["BM_DisplacementsWarmTrajectory (solve_cosserat_sequence)"] = seq
    return out


def cxx_figures(path):
    if not path or not os.access(path, os.X_OK):
        return {}
    p = subprocess.run(
        [path, "--benchmark_filter=BM_(TensionsCold|DisplacementsCold|DisplacementsWarmTrajectory)$",
         "--benchmark_format=json"],
        capture_output=True, text=True, check=True,
    )
    out = {}
    for b in json.loads(p.stdout)["benchmarks"]:
        out[b["name"]] = b["real_time"] if b["time_unit"] == "us" else b["real_time"] / 1000
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cxx", help="build/bench/bench_mechanics, for the C++ column")
    args = parser.parse_args()
    robot = endo.Robot.load()
    print(f"endo {endo.__version__}, Python {sys.version.split()[0]}, numpy {np.__version__}")
    for name, value, unit in python_figures(robot):
        print(f"  {name:<64} {value:10.3f} {unit}")
    py = cosserat_figures(robot)
    cxx = cxx_figures(args.cxx)
    print("  Cosserat solve (us per solve)                       Python       C++")
    for name, value in py.items():
        base = name.split(" ")[0]
        ref = cxx.get(base)
        print(f"  {name:<50} {value:10.1f} {ref if ref is None else f'{ref:9.1f}'}")


if __name__ == "__main__":
    main()
