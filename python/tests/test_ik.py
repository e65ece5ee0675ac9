"""Inverse kinematics from Python equals `endo ik --json`; unreachable targets raise
endo.SolveError naming the nearest reachable point; warm solvers follow paths."""

import numpy as np
import pytest

import endo


@pytest.mark.parametrize("target", [(40, 20, 120), (-30, 50, 100), (0, -60, 110)])
@pytest.mark.parametrize("goal", ["closest", "least-bending"])
def test_equals_cli(robot, cli_json, target, goal):
    j = cli_json("ik", "--to", *target, "--goal", goal)
    a = robot.ik(target, goal=goal)
    assert a.ok and j["status"] == "ok"
    np.testing.assert_allclose(a.tip_mm, j["tip_mm"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.theta1_deg, [s["theta1_deg"] for s in j["segments"]], atol=1e-9)
    np.testing.assert_allclose(a.theta2_deg, [s["theta2_deg"] for s in j["segments"]], atol=1e-9)
    np.testing.assert_array_equal(
        a.ticks, [[t["ticks"] for t in s["tendons"]] for s in j["segments"]]
    )
    np.testing.assert_allclose(a.jacobian, j["jacobian"], rtol=0, atol=1e-9)
    assert a.iterations == j["solver"]["iterations"]
    assert a.position_error_mm < 0.05
    # The answer is a configuration whose forward kinematics is the target.
    np.testing.assert_allclose(robot.tip_positions(a.theta1_deg, a.theta2_deg), target, atol=0.05)


def test_unreachable(robot, cli):
    with pytest.raises(endo.SolveError, match="unreachable") as info:
        robot.ik([0, 0, 170])
    r = info.value.result
    assert r.status == "unreachable" and not r.ok
    np.testing.assert_allclose(r.nearest_mm, [0, 0, 150], atol=1e-3)
    assert r.nearest_distance_mm == pytest.approx(20, abs=1e-3)
    assert r.theta1_deg is None
    code, out, err = cli("ik", "--to", 0, 0, 170)
    assert code == 1 and "20.000 mm" in out + err
    assert not robot.ik([0, 0, 170], check=False).ok


def test_direction_and_path(robot):
    a = robot.ik([30, 0, 130], direction=[1, 0, 1], model="pcc")
    assert a.ok and a.direction_error_rad < 2e-3
    solver = robot.ik_solver(model="cc", mapping="cc")
    path = [(20 + 2 * i, 10, 125) for i in range(6)]
    answers = [solver.solve(p) for p in path]
    assert all(x.ok for x in answers)
    assert all(x.warm for x in answers[1:])
    steps = [np.abs(np.subtract(b.theta2_deg, a.theta2_deg)).max() for a, b in zip(answers, answers[1:])]
    assert max(steps) < 10  # warm starts keep the path smooth
    solver.reset()
    solver.set_warm_start([0, 0, 0], [10, 10, 10])
    assert solver.solve(path[0]).ok


def test_bad_options(robot):
    with pytest.raises(ValueError, match="goal"):
        robot.ik([0, 0, 140], goal="fastest")
    with pytest.raises(ValueError, match="cosserat"):
        robot.ik([0, 0, 140], command="tendons")
    with pytest.raises(ValueError, match="to_mm"):
        robot.ik([0, 0])
    with pytest.raises(ValueError, match="direction"):
        robot.ik([0, 0, 140], direction=[0, 0, 0])
