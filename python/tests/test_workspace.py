"""The paper's workspace exploration from Python: the same motions, statistics and CSV as
`endo workspace`."""

import re

import numpy as np
import pytest


def test_paper_exploration_equals_cli(robot, cli, tmp_path):
    w = robot.explore_workspace()
    s = w.stats
    assert (s["composed"], s["reached"], s["skipped_below_base"]) == (1728, 1568, 160)
    assert len(w) == 1568 and w.tip_mm.shape == (1568, 3) and w.theta1_deg.shape == (1568, 3)
    assert w.servo_deg.shape == (1568, 3, 4) and w.index.dtype == np.int64
    code, out, err = cli("workspace", "--out", tmp_path / "cli")
    assert code == 0, err
    assert re.search(rf"servo limit clamped\s+{s['clamped_motions']} of", out)
    hull = float(re.search(r"convex hull volume\s+([\d.]+) cm\^3", out).group(1))
    assert s["hull_volume_mm3"] / 1000 == pytest.approx(hull, abs=0.05)
    reach = float(re.search(r"max radial reach\s+([\d.]+) mm", out).group(1))
    assert s["max_radial_mm"] == pytest.approx(reach, abs=0.05)
    w.write_csv(tmp_path / "mine.csv")
    assert (tmp_path / "mine.csv").read_text() == (tmp_path / "cli" / "workspace.csv").read_text()


def test_kept_motions_are_the_ones_above_the_base(robot):
    t1, t2 = robot.exploration_poses()
    assert t1.shape == (1728, 3)
    w = robot.explore_workspace(model="pcc", mapping="cc")
    kept = w.index
    np.testing.assert_allclose(w.theta1_deg, t1[kept], atol=1e-4)
    low = robot.lowest_backbone_z_mm(t1, t2)
    assert (low[kept] > -1e-3).all()
    assert (np.delete(low, kept) < 0).all()
    np.testing.assert_allclose(w.cc_tip_mm, robot.tip_positions(t1[kept], t2[kept]), atol=1e-4)
    np.testing.assert_allclose(
        w.tip_mm, robot.tip_frames(t1[kept], t2[kept], model="pcc")[:, :3, 3], atol=1e-4
    )


def test_denser_sampling_and_bad_options(robot):
    assert robot.exploration_poses(directions=2, bends=1)[0].shape == (8, 3)
    with pytest.raises(ValueError):
        robot.explore_workspace(directions=0)
    with pytest.raises(ValueError, match="model"):
        robot.explore_workspace(model="rigid")
