"""endo.Device against the digital twin (the real SerialControl firmware in simavr): replies
equal to what the host's own mapping predicts, errors as exceptions with the tool's exit
codes."""

import os

import numpy as np
import pytest

import endo


def test_pose_servos_and_status(twin, robot):
    with endo.Device(twin.port) as d:
        assert d.capabilities["segments"] == robot.segment_count
        assert any("endo-fw" in line for line in d.boot_lines)
        mapping = d.call("mapping")
        move = d.pose([0, 90, 180], [30, 20, 10])
        assert move.move_ms > 0 and move.clamped == 0
        assert d.wait() >= 1
        st = d.status()
        assert st.state == "holding" and st.move_ms == 0 and st.fields["mapping"] == mapping
        # The firmware's ticks are the ticks the host's mapping computes for the pose.
        expected = robot.servo_commands([0, 90, 180], [30, 20, 10], mapping=mapping)
        for i in range(3):
            for k in range(4):
                reading = d.servo(int(robot.channels[i, k]))
                assert reading.ticks == expected.ticks[i, k]
                assert reading.angle_deg == pytest.approx(expected.servo_deg[i, k], abs=0.02)
        t1, t2 = d.commanded_pose()
        np.testing.assert_allclose(t1, [0, 90, 180], atol=0.01)
        np.testing.assert_allclose(t2, [30, 20, 10], atol=0.01)
        assert d.segment(1, 45, 15).move_ms >= 0
        d.wait()
        np.testing.assert_allclose(d.commanded_pose()[0], [0, 45, 180], atol=0.01)
        assert d.gripper("open").move_ms >= 0
        assert set(d.gripper()) == {"angle_deg", "target_deg"}
        d.stop()
        assert d.status().state == "holding"
        reply = d.request("frobnicate")
        assert not reply.ok and "unknown command" in reply.error_reason
    assert d.closed


def test_errors_are_exceptions_with_exit_codes(twin, tmp_path):
    with endo.Device(twin.port, strict=True) as d:
        with pytest.raises(endo.DeviceError, match=r"out of range \(field 2\)") as info:
            d.pose([0, 0, 0], [95, 0, 0])
        assert info.value.exit_code == 1
        with pytest.raises(ValueError):
            d.pose([0, 0], [0, 0, 0])
        with pytest.raises(ValueError):
            d.gripper("half")
        assert float(d.call("speed")) > 0  # strict mode: numbered, checksummed, checked
    with pytest.raises(endo.SerialOpenError) as info:
        endo.Device(os.fspath(tmp_path / "no-such-port"))
    assert info.value.exit_code == 5
    twin.stop()
    with pytest.raises((endo.SerialOpenError, endo.DisconnectedError)):
        endo.Device(twin.port)


def test_silence_is_a_timeout(twin):
    import signal

    with endo.Device(twin.port, timeout_ms=300) as d:
        os.kill(twin._process.pid, signal.SIGSTOP)
        try:
            with pytest.raises(endo.DeviceTimeoutError) as info:
                d.status()
            assert info.value.exit_code == 4
        finally:
            os.kill(twin._process.pid, signal.SIGCONT)
