"""Calibration from Python: datasets with FILE:LINE:COL errors, scores equal to `endo evaluate
--json`, and a fit that recovers a known base placement."""

import json
import pathlib

import numpy as np
import pytest

import endo

TRUE_BASE_MM = (1.5, -2.0, 3.0)


def synthetic_csv(robot, truth, path, rows=60, seed=4):
    """Random poses; tips where the `truth` robot's CC model puts them, plus 0.05 mm noise."""
    rng = np.random.default_rng(seed)
    t1 = rng.uniform(0, 360, (rows, 3))
    t2 = rng.uniform(5, 60, (rows, 3))
    header = [f"theta{a}_deg_{s}" for s in (0, 1, 2) for a in (1, 2)]  # segments from 0
    cols = np.stack([t1, t2], axis=2).reshape(rows, 6)
    blank = path.with_suffix(".blank.csv")
    lines = [",".join(header + ["tip_x_mm", "tip_y_mm", "tip_z_mm"])]
    lines += [",".join(f"{v:.4f}" for v in c) + ",0,0,0" for c in cols]
    blank.write_text("\n".join(lines) + "\n")
    tips = truth.predict_tips(endo.Dataset.read(blank, truth), model="cc")["point_mm"]
    tips = tips + rng.normal(0, 0.05, tips.shape)
    lines = [lines[0]] + [
        ",".join(f"{v:.4f}" for v in c) + "," + ",".join(f"{v:.4f}" for v in t)
        for c, t in zip(cols, tips)
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def truth():
    text = pathlib.Path(endo.default_robot_path()).read_text()
    text += "\n[tracker]\nbase_position_mm = [%g, %g, %g]\n" % TRUE_BASE_MM
    return endo.Robot.from_text(text, "truth.toml")


def test_dataset_reading(robot, tmp_path, truth):
    path = synthetic_csv(robot, truth, tmp_path / "data.csv")
    data = endo.Dataset.read(path, robot)
    assert len(data) == 60 and data.kind == "pose"
    assert data.command.shape == (60, 6) and data.tip_mm.shape == (60, 3)
    assert set(data.split) == {"train", "test"}  # the documented block split
    assert data.lines[0] == 2
    bad = path.read_text().splitlines()
    bad[3] = bad[3].replace(",", ",x", 1)
    (tmp_path / "bad.csv").write_text("\n".join(bad) + "\n")
    with pytest.raises(endo.DatasetError, match=r"bad\.csv:4:\d+: ") as info:
        endo.Dataset.read(tmp_path / "bad.csv", robot)
    assert "not a number" in str(info.value)
    assert isinstance(info.value, endo.Error)


def test_evaluate_equals_cli(robot, truth, cli, tmp_path):
    path = synthetic_csv(robot, truth, tmp_path / "data.csv")
    data = endo.Dataset.read(path, robot)
    mine = robot.evaluate(data, models=["cc", "pcc"])
    code, _, err = cli("evaluate", path, "--model", "cc", "--json", tmp_path / "e.json", "--quiet")
    assert code == 0, err
    theirs = json.loads((tmp_path / "e.json").read_text())
    assert mine["models"][0]["sets"] == theirs["models"][0]["sets"]
    cc = mine["predictions"]["cc"]
    assert cc["ok"].all() and cc["point_mm"].shape == (60, 3)
    # The nominal robot misses the tracker offset: the mean error is the true base position.
    np.testing.assert_allclose((data.tip_mm - cc["point_mm"]).mean(axis=0), TRUE_BASE_MM, atol=0.05)
    # Against itself, the true robot's error is the noise.
    again = truth.evaluate(data)
    assert again["models"][0]["sets"]["all"]["raw"]["rmse_mm"] < 0.2


def test_calibrate_recovers_the_base(robot, truth, tmp_path):
    data = endo.Dataset.read(synthetic_csv(robot, truth, tmp_path / "data.csv"), robot)
    report = robot.calibrate(data, groups=["base"], starts=1)
    assert report.converged, report.message
    fitted = {e["name"]: e["value"] for e in report.estimates}
    base = [v for n, v in fitted.items() if "base_position" in n]
    np.testing.assert_allclose(base, TRUE_BASE_MM, atol=0.1)
    text = report.robot_file_text(
        pathlib.Path(endo.default_robot_path()).read_text(), "data.csv", "2026-12-18", 0.05
    )
    assert "base_position_mm" in text and "data.csv" in text
    calibrated = endo.Robot.from_text(text, "calibrated.toml")
    after = calibrated.evaluate(data)
    assert after["models"][0]["sets"]["all"]["raw"]["rmse_mm"] < 0.2
    with pytest.raises(ValueError):
        robot.calibrate(data, groups=["no-such-group"])
