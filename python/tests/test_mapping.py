"""The paper's and the CC mapping down to servo angles and PCA9685 ticks: equal to `endo fk
--json`, vectorized, refusing the bends the firmware refuses."""

import numpy as np
import pytest

POSES = [
    ([0, 90, 180], [30, 30, 30]),
    ([45, 200, 330], [90, 10, 60]),
    ([0, 0, 0], [90, 90, 90]),
    ([10, 100, 359], [5, 85, 0]),
]


@pytest.mark.parametrize("mapping", ["paper", "cc"])
@pytest.mark.parametrize("theta1,theta2", POSES)
def test_servo_chain_equals_cli(robot, cli_json, theta1, theta2, mapping):
    j = cli_json("fk", "--theta1", *theta1, "--theta2", *theta2, "--mapping", mapping)
    c = robot.servo_commands(theta1, theta2, mapping=mapping)
    pulls = robot.tendon_pulls(theta1, theta2, mapping=mapping)
    np.testing.assert_array_equal(pulls, c.pull_mm)
    names = {0: "ok", 1: "clamped_low", 2: "clamped_high"}
    for i, seg in enumerate(j["segments"]):
        for k, t in enumerate(seg["tendons"]):
            assert c.ticks[i, k] == t["ticks"]
            assert c.pull_mm[i, k] == pytest.approx(t["pull_mm"], abs=1e-6)
            assert c.servo_deg[i, k] == pytest.approx(t["servo_deg"], abs=1e-6)
            assert names[int(c.limit[i, k])] == t["limit"]
            assert robot.channels[i, k] == t["channel"]
    assert c.clamped == sum(1 for s in j["segments"] for t in s["tendons"] if t["limit"] != "ok")


def test_shapes_and_dtypes(robot):
    t1 = np.zeros((7, 2, 3))
    t2 = np.full((7, 2, 3), 40.0)
    c = robot.servo_commands(t1, t2)
    assert c.pull_mm.shape == (7, 2, 3, 4) and c.pull_mm.dtype == np.float64
    assert c.ticks.dtype == np.uint16 and c.limit.dtype == np.uint8
    assert c.clamped.shape == (7, 2)
    assert robot.tendon_pulls(t1, t2).shape == (7, 2, 3, 4)


def test_batch_equals_single(robot):
    rng = np.random.default_rng(3)
    t1 = rng.uniform(0, 360, (500, 3))
    t2 = rng.uniform(0, 90, (500, 3))
    for mapping in ("paper", "cc"):
        batch = robot.servo_commands(t1, t2, mapping=mapping)
        for n in (0, 123, 499):
            one = robot.servo_commands(t1[n], t2[n], mapping=mapping)
            np.testing.assert_array_equal(batch.ticks[n], one.ticks)
            np.testing.assert_array_equal(batch.pull_mm[n], one.pull_mm)


def test_cc_mapping_is_the_formula(robot):
    # Tendon k of segment i shortens by sum_{j<=i} r_k theta2_j cos(theta1_j - beta_k), in
    # micrometres (the board's integers).
    t1, t2 = np.array([20.0, 140.0, 260.0]), np.array([30.0, 50.0, 70.0])
    pulls = robot.tendon_pulls(t1, t2, mapping="cc")
    r, beta = robot.tendon_offset_mm, np.radians(robot.tendon_angle_deg)
    for i in range(3):
        expected = sum(
            r[i] * np.radians(t2[j]) * np.cos(np.radians(t1[j]) - beta[i]) for j in range(i + 1)
        )
        np.testing.assert_allclose(pulls[i], expected, atol=5e-3)


def test_pulls_to_servos(robot):
    c = robot.servo_commands([0, 90, 180], [30, 30, 30], mapping="cc")
    again = robot.servo_commands_from_pulls(c.pull_mm)
    np.testing.assert_array_equal(again.ticks, c.ticks)
    flat = robot.servo_commands_from_pulls(c.pull_mm.reshape(12))
    np.testing.assert_array_equal(flat.ticks, c.ticks)
    # A pull the pulley cannot make is clamped high, and reported.
    big = robot.servo_commands_from_pulls(np.full(12, 500.0))
    assert (big.limit == 2).all() and big.clamped == 12
    np.testing.assert_array_less(big.achieved_pull_mm, 500.0)


def test_bends_the_firmware_refuses(robot, cli):
    with pytest.raises(ValueError, match=r"theta2_deg: segment 0: 95.00 deg is outside 0..90.00"):
        robot.servo_commands([0, 0, 0], [95, 0, 0])
    with pytest.raises(ValueError, match=r"theta2_deg\[1\]: segment 2"):
        robot.tendon_pulls([[0, 0, 0], [0, 0, 0]], [[0, 0, 0], [0, 0, -1]])
    code, _, err = cli("fk", "--theta1", 0, 0, 0, "--theta2", 95, 0, 0)
    assert code == 64 and "95.00 deg is outside 0..90.00 deg" in err
    clamped = robot.servo_commands([0, 0, 0], [95, 0, 0], clamp=True)
    np.testing.assert_array_equal(clamped.ticks, robot.servo_commands([0, 0, 0], [90, 0, 0]).ticks)


def test_bad_mapping_and_pulls(robot):
    with pytest.raises(ValueError, match="mapping"):
        robot.tendon_pulls([0, 0, 0], [0, 0, 0], mapping="exact")
    with pytest.raises(ValueError, match="one value per tendon"):
        robot.servo_commands_from_pulls(np.zeros(11))
    with pytest.raises(ValueError, match="finite"):
        robot.servo_commands_from_pulls(np.full(12, np.inf))
