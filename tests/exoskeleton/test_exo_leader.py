"""LeaderArm: the composed object a recorder uses (emulator on a pty, background reads, trigger, 40 Hz commands)."""

import time

import numpy as np

from exoskeleton import ENGAGED, HOLD, ExoBusConfig, ExoCalibration, ExoConfig, LeaderArm, RobotLimits

LIMITS = RobotLimits(np.full(7, -3.0), np.full(7, 3.0), np.full(7, 1.3))


def wait_for(cond, timeout=5.0):
    deadline = time.monotonic() + timeout
    while not cond() and time.monotonic() < deadline:
        time.sleep(0.005)
    return cond()


def test_leader_arm_streams_commands_and_trigger_events(emulator):
    cal = ExoCalibration.from_posture([0.0] * 7, 0.0, [0.0] * 7, [1] * 7, [1.0] * 7)
    q_op = np.array([0.1, -0.2, 0.3, 0.4, -0.1, 0.2, 0.0])
    emulator.set_angles([*cal.to_exo(q_op), 0.0])
    events = []
    with LeaderArm(ExoConfig(bus=ExoBusConfig(port=emulator.port)), LIMITS, cal, notify=events.append) as arm:
        assert wait_for(lambda: arm.health().samples >= 10)
        cmd = arm.command(q_op, time.monotonic_ns())
        assert cmd.state == ENGAGED and events[-1].kind == "engaged"
        emulator.set_angles([*cal.to_exo(q_op), 0.5])  # press the trigger ...
        assert wait_for(lambda: arm.recording)
        emulator.set_angles([*cal.to_exo(q_op), 0.0])  # ... and release it
        time.sleep(0.05)
        samples = arm.drain()
        assert len(samples) >= 10 and all(b.t_ns > a.t_ns for a, b in zip(samples, samples[1:]))
        assert [e.kind for e in arm.trigger_events()] == ["start"] and arm.recording


def test_wait_for_sample_returns_a_fresh_one_or_none_when_the_bus_is_silent(emulator):
    cal = ExoCalibration.from_posture([0.0] * 7, 0.0, [0.0] * 7, [1] * 7, [1.0] * 7)
    cfg = ExoConfig(bus=ExoBusConfig(port=emulator.port, retries=0))
    with LeaderArm(cfg, LIMITS, cal) as arm:
        s = arm.wait_for_sample(0.01)
        assert s is not None and time.monotonic_ns() - s.t_ns < 0.2e9
        emulator.remove_servo(4)  # every read fails from now on
        assert wait_for(lambda: arm.health().consecutive_failures >= 1)
        t0 = time.monotonic()
        assert arm.wait_for_sample(0.01, timeout_s=0.2) is None
        assert time.monotonic() - t0 >= 0.2
        emulator.restore_servo(4)
        assert arm.wait_for_sample(0.01, timeout_s=5.0) is not None


def test_leader_arm_holds_and_reports_a_lost_servo_then_pairs_again(emulator):
    cal = ExoCalibration.from_posture([0.0] * 7, 0.0, [0.0] * 7, [1] * 7, [1.0] * 7)
    q = np.array([0.1, -0.2, 0.3, 0.4, -0.1, 0.2, 0.0])
    emulator.set_angles([*cal.to_exo(q), 0.0])
    events = []
    cfg = ExoConfig(bus=ExoBusConfig(port=emulator.port, retries=0))
    with LeaderArm(cfg, LIMITS, cal, notify=events.append) as arm:
        assert wait_for(lambda: arm.health().samples >= 5)
        assert arm.command(q, time.monotonic_ns()).state == ENGAGED
        emulator.remove_servo(4)
        assert wait_for(lambda: arm.health().consecutive_failures >= 2)
        time.sleep(cfg.teleop.stale_timeout_s)
        cmd = arm.command(q, time.monotonic_ns())
        assert cmd.state == HOLD and not np.any(cmd.velocity) and cmd.target is None
        assert events[-1].kind == "hold_bus_lost" and arm.health().diagnosis[4] != "ok"
        stale = arm.latest()
        assert stale.t_ns == arm.health().last_ok_ns  # the last good sample keeps its own (old) timestamp
        emulator.restore_servo(4)
        assert wait_for(lambda: arm.health().consecutive_failures == 0)
        assert arm.command(q, time.monotonic_ns()).state == ENGAGED  # within tolerance: engages again
