"""CC/PCC forward kinematics: every disc frame equals what `endo fk --json` prints, batches
equal single calls, the batch fast path equals the frames, shapes and dtypes."""

import numpy as np
import pytest

import endo

POSES = [
    ([0, 90, 180], [30, 30, 30]),
    ([0, 0, 0], [0, 0, 0]),
    ([45, 200, 330], [90, 10, 60]),
    ([12.5, 0, 271], [1e-4, 89.9, 45]),
]


def cli_frames(cli_json, theta1, theta2, model):
    j = cli_json("fk", "--theta1", *theta1, "--theta2", *theta2, "--model", model)
    discs = np.array(
        [np.block([[np.array(d["rotation"]), np.array(d["position_mm"])[:, None]], [0, 0, 0, 1]])
         for d in j["discs"]]
    )
    t = j["tip"]
    tip = np.block([[np.array(t["rotation"]), np.array(t["position_mm"])[:, None]], [0, 0, 0, 1]])
    return discs, [d["segment"] for d in j["discs"]], tip


@pytest.mark.parametrize("model", ["cc", "pcc"])
@pytest.mark.parametrize("theta1,theta2", POSES)
def test_frames_equal_cli(robot, cli_json, theta1, theta2, model):
    frames = robot.fk(theta1, theta2, model=model)
    discs, segments, tip = cli_frames(cli_json, theta1, theta2, model)
    assert frames.discs.shape == (15, 4, 4) and frames.discs.dtype == np.float64
    np.testing.assert_allclose(frames.discs, discs, rtol=0, atol=1e-9)
    np.testing.assert_allclose(frames.tip, tip, rtol=0, atol=1e-9)
    assert frames.segment_of_disc.tolist() == segments
    assert frames.segment_ends.shape == (3, 4, 4)
    np.testing.assert_allclose(frames.segment_ends[-1], frames.tip, atol=1e-12)
    np.testing.assert_allclose(frames.positions_mm, frames.discs[:, :3, 3])


def test_radians_equal_degrees(robot):
    a = robot.fk([45, 200, 330], [90, 10, 60])
    b = robot.fk(theta1_rad=np.radians([45, 200, 330]), theta2_rad=np.radians([90, 10, 60]))
    np.testing.assert_allclose(a.discs, b.discs, atol=1e-5)


def test_batches_have_the_batch_shape_and_equal_single_calls(robot):
    rng = np.random.default_rng(1)
    t1 = rng.uniform(0, 360, (4, 5, 3))
    t2 = rng.uniform(0, 90, (4, 5, 3))
    frames = robot.fk(t1, t2, model="pcc")
    assert frames.discs.shape == (4, 5, 15, 4, 4)
    assert frames.tip.shape == (4, 5, 4, 4)
    single = robot.fk(t1[2, 3], t2[2, 3], model="pcc")
    np.testing.assert_array_equal(frames.discs[2, 3], single.discs)
    tips = robot.tip_frames(t1, t2, model="pcc")
    np.testing.assert_array_equal(tips, frames.tip)


def test_fast_tip_positions_equal_the_frames(robot):
    rng = np.random.default_rng(2)
    t1 = rng.uniform(-360, 720, (2000, 3))
    t2 = rng.uniform(0, 180, (2000, 3))
    fast = robot.tip_positions(t1, t2)
    assert fast.shape == (2000, 3) and fast.dtype == np.float64
    np.testing.assert_allclose(fast, robot.tip_frames(t1, t2)[:, :3, 3], rtol=0, atol=1e-9)


def test_straight_spine_and_backbone(robot):
    tip = robot.tip_positions([0, 0, 0], [0, 0, 0])
    np.testing.assert_allclose(tip, [0, 0, robot.spine_length_mm], atol=1e-9)
    line = robot.backbone([0, 90, 180], [30, 30, 30], samples_per_segment=8)
    assert line.shape == (25, 3)
    np.testing.assert_allclose(line[-1], robot.tip_positions([0, 90, 180], [30, 30, 30]), atol=1e-9)
    assert robot.lowest_backbone_z_mm([0, 0, 0], [0, 0, 0]) == pytest.approx(0)
    # Three 90 deg bends the same way curl the spine below the base.
    assert robot.lowest_backbone_z_mm([0, 0, 0], [90, 90, 90]) < -1


def test_arc_frame():
    f = endo.arc_frame(0.0, np.pi / 2, 50.0, 50.0)
    np.testing.assert_allclose(f[:3, 3], [100 / np.pi, 0, 100 / np.pi], atol=1e-12)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(theta1_deg=[0, 0], theta2_deg=[0, 0]), "3 segments"),
        (dict(theta1_deg=[0, 0, 0], theta2_deg=[[0, 0, 0]]), "shape"),
        (dict(theta1_deg=[0, 0, np.nan], theta2_deg=[0, 0, 0]), "finite"),
        (dict(theta1_deg=[0, 0, 0], theta2_deg=[0, 0, 0], theta1_rad=[0, 0, 0]), "once"),
        (dict(theta1_deg=[0, 0, 0]), "both"),
        (dict(theta1_deg=["a", 0, 0], theta2_deg=[0, 0, 0]), ""),
    ],
)
def test_bad_configurations_raise(robot, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        robot.fk(**kwargs)


def test_unknown_model(robot):
    with pytest.raises(ValueError, match="model"):
        robot.fk([0, 0, 0], [0, 0, 0], model="cosserat")
