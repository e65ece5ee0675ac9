"""Robot files: loading, validation errors with FILE:LINE:COL, the numbers they hold."""

import pathlib

import numpy as np
import pytest

import endo


def test_default_robot(robot):
    assert robot.segment_count == 3
    assert robot.tendon_counts == [4, 4, 4]
    assert robot.tendon_count == 12
    assert robot.disc_counts == [5, 5, 5]
    assert robot.source_path == endo.default_robot_path()
    np.testing.assert_allclose(robot.segment_lengths_mm, [50, 50, 50], atol=1e-4)
    assert robot.spine_length_mm == pytest.approx(150, abs=1e-3)
    np.testing.assert_allclose(robot.max_bend_deg, [90, 90, 90], atol=1e-4)
    np.testing.assert_allclose(robot.tendon_angle_deg[0], [0, 90, 180, 270], atol=1e-4)
    # Servo channel = 4 * segment + cardinal (DESIGN.md), the gripper on the 13th channel.
    np.testing.assert_array_equal(robot.channels, np.arange(12).reshape(3, 4))
    assert robot.gripper_channel == 12
    assert robot.default_mapping in ("paper", "cc")
    assert "ENDO" in repr(robot)


def test_design_matches_cli(robot, cli_json):
    mine = robot.design()
    theirs = cli_json("design")
    assert len(mine["segments"]) == 3
    # eq. (1): R_i psi_max = sum_{j<=i} S_j,max; the README's table gives 5.48, 10.95, 16.43 mm.
    np.testing.assert_allclose(
        [s["pulley_radius_mm"] for s in mine["segments"]], [5.48, 10.95, 16.43], atol=0.005
    )
    assert mine["bom_total"] == pytest.approx(100.74, abs=0.005)
    assert mine["bom_total"] == theirs["bom_total"]
    assert mine["spine_length_mm"] == theirs["spine_length_mm"]
    assert mine["sweep_poses"] == theirs["sweep_poses"]
    for a, b in zip(mine["segments"], theirs["segments"]):
        for key in ("length_mm", "max_pull_mm", "cumulative_pull_mm", "pulley_radius_mm"):
            assert a[key] == b[key], key
        assert [a["paper"]["min_deg"], a["paper"]["max_deg"]] == b["paper_servo_deg"]
        assert [a["cc"]["min_deg"], a["cc"]["max_deg"]] == b["cc_servo_deg"]
        assert a["cc"]["slack_poses"] == b["cc_slack_poses"]
        assert a["paper"]["clamped_poses"] == b["paper_clamped_poses"]


def test_load_path_object_and_text(robot):
    again = endo.Robot.load(pathlib.Path(endo.default_robot_path()))
    assert again.name == robot.name
    text = pathlib.Path(endo.default_robot_path()).read_text()
    parsed = endo.Robot.from_text(text, "copy.toml")
    assert parsed.source_path == "copy.toml"
    np.testing.assert_array_equal(parsed.tendon_offset_mm, robot.tendon_offset_mm)


def test_bad_file_raises_with_line_and_column(tmp_path):
    text = pathlib.Path(endo.default_robot_path()).read_text()
    bad = text.replace("[pca9685]", "[pca9685]\nframe_hz = 5000", 1)
    assert bad != text
    with pytest.raises(endo.RobotFileError) as info:
        endo.Robot.from_text(bad, "variant.toml")
    message = str(info.value)
    assert message.startswith("variant.toml:")
    line, column = message.split(":")[1:3]
    assert int(line) > 0 and int(column) > 0
    assert "frame_hz" in message
    assert info.value.exit_code == 2
    assert isinstance(info.value, endo.Error)


def test_unknown_field_and_missing_file(tmp_path):
    with pytest.raises(endo.RobotFileError, match=r"^x\.toml:1:17: no_such_field: unknown field"):
        endo.Robot.from_text("no_such_field = 1\n", "x.toml")
    with pytest.raises(endo.RobotFileError, match="nothing-here.toml"):
        endo.Robot.load(tmp_path / "nothing-here.toml")


def test_exit_codes_of_the_exception_classes():
    assert endo.RobotFileError.exit_code == 2
    assert endo.DeviceError.exit_code == 1
    assert endo.DisconnectedError.exit_code == 3
    assert endo.DeviceTimeoutError.exit_code == 4
    assert endo.SerialOpenError.exit_code == 5
    assert issubclass(endo.SerialOpenError, endo.SerialError)
    assert issubclass(endo.SolveError, endo.Error)
