"""The Cosserat rod from Python equals `endo fk --model cosserat --json`: by configuration
(the mapping's clamped servo pulls), by tensions, by displacements, with gravity and tip loads;
failures raise endo.SolveError with the result attached."""

import numpy as np
import pytest

import endo


def cli_cosserat(cli_json, *args):
    j = cli_json("fk", "--model", "cosserat", *args)
    c = j["cosserat"]
    table = lambda key: np.array([t[key] for t in c["tendons"]]).reshape(3, 4)  # noqa: E731
    tip = j["tip"]
    return {
        "tensions_N": table("tension_N"),
        "length_change_mm": table("length_change_mm"),
        "slack_mm": table("slack_mm"),
        "tip_mm": np.array(tip["position_mm"]),
        "tip_rotation": np.array(tip["rotation"]),
        "discs_mm": np.array([d["position_mm"] for d in j["discs"]]),
        "iterations": c["iterations"],
    }


def check_equal(result, expected):
    assert result.ok and result.status == "ok"
    np.testing.assert_allclose(result.tip[:3, 3], expected["tip_mm"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.tip[:3, :3], expected["tip_rotation"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.discs[:, :3, 3], expected["discs_mm"], rtol=0, atol=1e-9)
    for key in ("tensions_N", "length_change_mm", "slack_mm"):
        np.testing.assert_allclose(getattr(result, key), expected[key], rtol=0, atol=1e-9)
    assert result.iterations == expected["iterations"]


def test_by_configuration_equals_cli(robot, cli_json):
    expected = cli_cosserat(
        cli_json, "--theta1", 0, 90, 180, "--theta2", 30, 20, 10, "--mapping", "cc"
    )
    result = robot.solve_cosserat(theta1_deg=[0, 90, 180], theta2_deg=[30, 20, 10], mapping="cc")
    check_equal(result, expected)
    # Gravity sags the tip: the same drive without it ends higher.
    weightless = robot.solve_cosserat(
        theta1_deg=[0, 90, 180], theta2_deg=[30, 20, 10], mapping="cc", gravity_mps2=[0, 0, 0]
    )
    assert result.tip[2, 3] < weightless.tip[2, 3]


def test_by_tensions_without_gravity_equals_cli(robot, cli_json):
    tensions = [2, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 1]
    expected = cli_cosserat(cli_json, "--tensions", *tensions, "--no-gravity")
    result = robot.solve_cosserat(tensions_N=tensions, gravity_mps2=[0, 0, 0])
    check_equal(result, expected)
    np.testing.assert_allclose(result.tensions_N.reshape(12), tensions)


def test_by_displacements_with_tip_load_equals_cli(robot, cli_json):
    d = np.zeros((3, 4))
    d[0, 0], d[1, 1], d[2, 3] = 2, 1, 3
    expected = cli_cosserat(
        cli_json, "--displacements", *d.reshape(12), "--tip-force", 0, 0.1, 0,
        "--tip-moment", 1, 0, 0,
    )
    result = robot.solve_cosserat(
        displacements_mm=d, tip_force_N=[0, 0.1, 0], tip_moment_Nmm=(1, 0, 0)
    )
    check_equal(result, expected)
    assert (result.slack_mm >= -1e-9).all() and (result.tensions_N >= -1e-9).all()
    # A tendon is either taut or slack (complementarity).
    assert (np.minimum(result.tensions_N, result.slack_mm) < 1e-6).all()


def test_samples_and_shapes(robot):
    r = robot.solve_cosserat(theta1_deg=[0, 0, 0], theta2_deg=[20, 20, 20])
    n = r.s_mm.shape[0]
    assert n > 15
    assert r.positions_mm.shape == (n, 3) and r.rotations.shape == (n, 3, 3)
    assert r.forces_N.shape == (n, 3) and r.moments_Nmm.shape == (n, 3)
    assert r.curvatures_per_mm.shape == (n, 3) and r.sample_segments.shape == (n,)
    assert (np.diff(r.s_mm) >= 0).all()
    np.testing.assert_allclose(r.positions_mm[-1], r.tip[:3, 3], atol=1e-9)
    assert r.discs.shape == (15, 4, 4) and r.segment_ends.shape == (3, 4, 4)
    assert r.tensions_N.shape == (3, 4)
    # The base carries the weight of the discs: the reaction is vertical and positive.
    assert r.base_force_N[2] > 0
    no_samples = robot.solve_cosserat(
        theta1_deg=[0, 0, 0], theta2_deg=[20, 20, 20], record_samples=False
    )
    np.testing.assert_allclose(no_samples.tip, r.tip, atol=1e-9)


def test_warm_start_and_sequence(robot):
    warm = endo.CosseratWarmStart()
    assert not warm.valid
    d = np.zeros((5, 12))
    d[:, 0] = np.linspace(0.5, 2.5, 5)
    singles = [robot.solve_cosserat(displacements_mm=row, warm=warm) for row in d]
    assert warm.valid
    seq = robot.solve_cosserat_sequence(d)
    assert len(seq) == 5 and all(r.ok for r in seq)
    for a, b in zip(singles, seq):
        np.testing.assert_allclose(a.tip[:3, 3], b.tip[:3, 3], atol=1e-5)
    # Warm solves take fewer iterations than the cold first one.
    assert sum(r.iterations for r in seq[1:]) < 4 * seq[0].iterations
    warm.reset()
    assert not warm.valid


def test_failure_raises_with_result(robot):
    with pytest.raises(endo.SolveError, match="not-converged") as info:
        robot.solve_cosserat(displacements_mm=np.full(12, 3.0), max_iterations=1)
    assert not info.value.result.ok
    assert info.value.result.status == "not-converged"
    assert info.value.exit_code == 1
    quiet = robot.solve_cosserat(displacements_mm=np.full(12, 3.0), max_iterations=1, check=False)
    assert not quiet.ok


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(), "one drive"),
        (dict(tensions_N=np.zeros(12), displacements_mm=np.zeros(12)), "one drive"),
        (dict(tensions_N=[-1] + [0] * 11), "negative"),
        (dict(tensions_N=np.zeros(10)), "one value per tendon"),
        (dict(tensions_N=np.zeros(12), gravity_mps2=[0, 0]), "3 values"),
        (dict(tensions_N=np.zeros(12), base_rotation=np.ones((3, 3))), "rotation"),
        (dict(theta1_deg=[0, 0, 0], theta2_deg=[100, 0, 0]), "outside"),
    ],
)
def test_bad_input(robot, kwargs, match):
    with pytest.raises(ValueError, match=match):
        robot.solve_cosserat(**kwargs)


def test_cc_inverse(robot):
    pulls = robot.tendon_pulls([30, 120, 250], [40, 20, 60], mapping="cc")
    inv = robot.cc_pose_from_displacements(pulls)
    np.testing.assert_allclose(inv["theta2_deg"], [40, 20, 60], atol=0.05)
    np.testing.assert_allclose(inv["theta1_deg"], [30, 120, 250], atol=0.1)
    assert inv["residual_mm"] < 1e-2
