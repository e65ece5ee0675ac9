#!/usr/bin/env python3
"""A tour of the endo Python module on the default ENDO (robots/endo.toml):

1. the paper's workspace exploration (1728 motions) drawn in the paper's four views;
2. a Cosserat shape under gravity next to the constant-curvature shape commanded;
3. the digital twin (the real firmware in simavr) driven through a few poses, each servo's
   reported PCA9685 ticks checked against the host's prediction.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/endo_tour.py --out out/python

Writes OUT/workspace.png, OUT/cosserat.png and OUT/twin.png. Runs in the test suite
(ctest -R python_example) so that it keeps working; about 5 s.
"""

import argparse
import os
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import endo  # noqa: E402


def draw_workspace(robot, out):
    ws = robot.explore_workspace()  # the paper's 4 x 3 states per segment, constant curvature
    s = ws.stats
    tip = ws.tip_mm
    rest = robot.backbone([0] * robot.segment_count, [0] * robot.segment_count)
    fig = plt.figure(figsize=(11, 9))
    views = [("Y-Z", 1, 2), ("X-Z", 0, 2), ("X-Y", 0, 1)]
    for n, (title, a, b) in enumerate(views):
        ax = fig.add_subplot(2, 2, n + 1)
        ax.scatter(tip[:, a], tip[:, b], s=3, c=tip[:, 2], cmap="viridis")
        ax.plot(rest[:, a], rest[:, b], "k-", lw=2, label="spine at rest")
        ax.set_title(title)
        ax.set_xlabel("xyz"[a] + " (mm)")
        ax.set_ylabel("xyz"[b] + " (mm)")
        ax.set_aspect("equal")
    ax = fig.add_subplot(2, 2, 4, projection="3d")
    ax.scatter(tip[:, 0], tip[:, 1], tip[:, 2], s=2, c=tip[:, 2], cmap="viridis")
    ax.plot(rest[:, 0], rest[:, 1], rest[:, 2], "k-", lw=2)
    ax.set_title("isometric")
    fig.suptitle(
        f"{robot.name}: {s['reached']} of {s['composed']} motions above the base, "
        f"hull {s['hull_volume_mm3'] / 1000:.1f} cm^3"
    )
    fig.savefig(out / "workspace.png", dpi=80)
    plt.close(fig)
    print(
        f"workspace: {s['reached']} motions kept, {s['skipped_below_base']} below the base, "
        f"max reach {s['max_reach_mm']:.1f} mm -> {out / 'workspace.png'}"
    )


def draw_cosserat(robot, out):
    theta1, theta2 = [0, 0, 0], [30, 30, 30]
    rod = robot.solve_cosserat(theta1_deg=theta1, theta2_deg=theta2, mapping="cc")  # gravity on
    light = robot.solve_cosserat(
        theta1_deg=theta1, theta2_deg=theta2, mapping="cc", gravity_mps2=[0, 0, 0]
    )
    cc = robot.backbone(theta1, theta2)
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(cc[:, 0], cc[:, 2], "k--", label="constant curvature (commanded)")
    ax.plot(light.positions_mm[:, 0], light.positions_mm[:, 2], label="Cosserat, no gravity")
    ax.plot(rod.positions_mm[:, 0], rod.positions_mm[:, 2], label="Cosserat, gravity")
    ax.plot(rod.discs[:, 0, 3], rod.discs[:, 2, 3], "o", ms=4, label="discs (gravity)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_aspect("equal")
    ax.legend(loc="lower left", fontsize=8)
    taut = int((rod.tensions_N > 1e-6).sum())
    ax.set_title(f"{rod.status}, {rod.iterations} iterations, {taut} tendons taut")
    fig.savefig(out / "cosserat.png", dpi=80)
    plt.close(fig)
    sag = light.tip[2, 3] - rod.tip[2, 3]
    print(f"cosserat: tip {np.round(rod.tip[:3, 3], 2)} mm, gravity sag {sag:.2f} mm -> {out / 'cosserat.png'}")


def drive_twin(robot, out):
    try:
        endo.find_twin()
    except FileNotFoundError as e:
        print(f"twin: skipped ({e})")
        return
    poses = [([0, 90, 180], [30, 20, 10]), ([45, 45, 45], [60, 30, 0]), ([270, 0, 90], [20, 40, 60])]
    reported, predicted = [], []
    with endo.Twin() as twin, endo.Device(twin.port) as device:
        mapping = device.call("mapping")
        for theta1, theta2 in poses:
            move = device.pose(theta1, theta2)
            device.wait()
            expected = robot.servo_commands(theta1, theta2, mapping=mapping)
            ticks = [device.servo(int(ch)).ticks for ch in robot.channels.reshape(-1)]
            reported.append(ticks)
            predicted.append(expected.ticks.reshape(-1).tolist())
            print(f"twin: pose {theta1} {theta2}: {move.move_ms} ms, ticks {ticks}")
    reported, predicted = np.array(reported), np.array(predicted)
    assert (reported == predicted).all(), "the firmware's ticks differ from the host's"
    fig, ax = plt.subplots(figsize=(7, 4))
    for n in range(len(poses)):
        ax.plot(predicted[n], "o", mfc="none", label=f"pose {n}: host")
        ax.plot(reported[n], "x", label=f"pose {n}: twin")
    ax.set_xlabel("servo channel")
    ax.set_ylabel("PCA9685 ticks")
    ax.legend(fontsize=7, ncol=3)
    fig.savefig(out / "twin.png", dpi=80)
    plt.close(fig)
    print(f"twin: {len(poses)} poses, every servo's ticks as predicted -> {out / 'twin.png'}")


def main():
    parser = argparse.ArgumentParser(description="A tour of the endo Python module")
    parser.add_argument("--out", default="out/python", help="folder for the PNGs")
    parser.add_argument("--robot", help="robot file (default: the default ENDO)")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    os.makedirs(out, exist_ok=True)
    robot = endo.Robot.load(args.robot)
    print(robot)
    draw_workspace(robot, out)
    draw_cosserat(robot, out)
    drive_twin(robot, out)


if __name__ == "__main__":
    main()
