"""Teleoperation: mapping, clamping, paired start (never a jump), holds on faults, trigger hysteresis."""

import numpy as np
import pytest

from exoskeleton import (ENGAGED, HOLD, PAIRING, REFUSED, ExoSample, RobotLimits, TeleopConfig, Teleoperator,
                         Trigger, TriggerConfig)
from exoskeleton.bench import identity_calibration, simulate_paired_start

LIMITS = RobotLimits(np.array([-6.28, -2.41, -6.28, -2.66, -6.28, -2.23, -6.28]),
                     np.array([6.28, 2.41, 6.28, 2.66, 6.28, 2.23, 6.28]),
                     np.array([1.3963] * 4 + [1.2218] * 3))
DT = 25_000_000


def sample(q, k=0, hw=None):
    return ExoSample(k * DT, k, np.asarray(q, float), np.zeros(7), 0.0, hw or {})


def run(teleop, exo_fn, q0, ticks):
    q, cmds = np.asarray(q0, float), []
    for k in range(ticks):
        cmd = teleop.step(sample(exo_fn(k), k), q, k * DT)
        q = q + cmd.velocity * DT / 1e9
        cmds.append(cmd)
    return q, cmds


@pytest.mark.parametrize("joint", range(7))
def test_paired_start_half_a_radian_away_never_steps_beyond_the_bound(joint):
    cfg = TeleopConfig()
    out = simulate_paired_start(LIMITS, 0.5, joint=joint, cfg=cfg)
    assert out["approach_max_step_rad"] <= cfg.approach_speed_rad_s / cfg.rate_hz + 1e-12
    assert out["max_step_rad"] <= cfg.max_command_step_rad + 1e-12
    assert out["engaged_after_s"] is not None and out["final_error_rad"] < 1e-6


def test_pairing_refused_with_per_joint_deltas_and_no_motion():
    events = []
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig(pair_mode="refuse"), notify=events.append)
    exo = np.array([0, 0.5, 0, 0, 0, -0.2, 0])
    q, cmds = run(teleop, lambda k: exo, np.zeros(7), 10)
    assert all(c.state == REFUSED and not np.any(c.velocity) for c in cmds)
    assert [e.kind for e in events] == ["pairing_refused"]
    np.testing.assert_allclose(events[0].data["deltas"], exo)
    assert "j2 +0.500" in events[0].message and "j6 -0.200" in events[0].message
    # The operator brings the exoskeleton to the robot: it engages without the robot having moved.
    q, cmds = run(teleop, lambda k: np.full(7, 0.01), q, 2)
    assert cmds[-1].state == ENGAGED and np.allclose(q, np.full(7, 0.01), atol=0.02)


def test_too_far_refuses_even_in_approach_mode():
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig(approach_max_delta_rad=1.0))
    _, cmds = run(teleop, lambda k: [0, 0, 0, 1.5, 0, 0, 0], np.zeros(7), 3)
    assert cmds[-1].state == REFUSED and not np.any(cmds[-1].velocity)


def test_commands_respect_velocity_and_position_limits_and_return_what_was_sent():
    cfg = TeleopConfig(pair_tolerance_rad=10.0, approach_max_delta_rad=20.0, max_command_step_rad=1.0)
    teleop = Teleoperator(identity_calibration(), LIMITS, cfg)
    far = np.array([3.0, 3.0, 0, 0, 0, 0, 0])  # joint 2 beyond its 2.41 limit
    q, cmds = run(teleop, lambda k: far, np.zeros(7), 200)
    vel = np.stack([c.velocity for c in cmds])
    assert np.all(np.abs(vel) <= LIMITS.velocity + 1e-12)
    assert cmds[5].clamped[0] and cmds[5].clamped[1]
    assert q[1] <= LIMITS.upper[1] - cfg.position_margin_rad + 1e-9
    assert cmds[-1].target[1] == pytest.approx(LIMITS.upper[1] - cfg.position_margin_rad)
    assert q[0] == pytest.approx(3.0, abs=1e-3)


def test_tracking_follows_a_moving_exoskeleton():
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig())
    traj = lambda k: 0.3 * np.sin(2 * np.pi * k / 160 + np.arange(7))  # 4 s period
    q, cmds = run(teleop, traj, traj(0), 320)
    assert all(c.state == ENGAGED for c in cmds)
    assert np.max(np.abs(q - traj(319))) < 0.02


def test_continuous_joint_is_followed_across_the_leaders_wrap():
    """A leader reads a continuous joint modulo a turn: passing pi it reads -pi. Teleop must follow the robot
    through (no 'target jumped' hold, no command of a turn back), and a non-continuous joint still holds."""
    cont = RobotLimits(LIMITS.lower, LIMITS.upper, LIMITS.velocity, continuous=[True, False] * 3 + [True])
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731  (what the leader's encoder reports)
    sweep = lambda k: np.array([2.9 + 0.01 * k, 0, 0, 0, 0, 0, -2.9 - 0.01 * k])  # noqa: E731  (both cross pi)
    teleop = Teleoperator(identity_calibration(), cont, TeleopConfig())
    q, cmds = run(teleop, lambda k: wrap(sweep(k)), sweep(0), 60)
    assert all(c.state == ENGAGED for c in cmds), {c.reason for c in cmds}
    assert q[0] > np.pi + 0.2 and q[6] < -np.pi - 0.2  # on past the wrap (the leader read about -2.9 / 2.9)
    assert np.max(np.abs(q - sweep(59))) < 0.05
    assert max(np.max(np.abs(c.velocity)) for c in cmds) < 1.0  # never a command back around the turn
    # without the continuous flag the same sweep is a 2 pi jump: the robot holds
    plain = Teleoperator(identity_calibration(), LIMITS, TeleopConfig())
    _, cmds = run(plain, lambda k: wrap(sweep(k)), sweep(0), 60)
    assert any(c.state == HOLD for c in cmds)


def test_target_step_hold_then_repair_without_a_jump():
    events = []
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig(), notify=events.append)
    exo = lambda k: np.zeros(7) if k < 5 else np.array([0.4, 0, 0, 0, 0, 0, 0])  # a 0.4 rad jump at tick 5
    q, cmds = run(teleop, exo, np.zeros(7), 6)
    assert cmds[4].state == ENGAGED and cmds[5].state == HOLD and not np.any(cmds[5].velocity)
    assert events[-1].kind == "hold_target_step" and "joint 1" in events[-1].message
    q, cmds = run(teleop, lambda k: np.array([0.4, 0, 0, 0, 0, 0, 0]), q, 3)
    assert cmds[0].state == PAIRING  # the hold cleared: slow approach, not a 0.4 rad step
    assert max(np.max(np.abs(c.velocity)) for c in cmds) <= TeleopConfig().approach_speed_rad_s + 1e-12


def test_pair_again_after_the_robot_was_moved_pairs_without_a_hold_or_a_jump():
    """A scene reset moves the robot and the operator moves the leader to the new pose: paired afresh, that is
    an approach (or, within tolerance, engaged at once), not a target-step fault."""
    events = []
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig(), notify=events.append)
    q, cmds = run(teleop, lambda k: np.zeros(7), np.zeros(7), 3)
    assert cmds[-1].state == ENGAGED
    new_pose = np.array([0.0, 0.4, 0, -0.3, 0, 0, 0])
    teleop.pair_again()
    assert teleop.state == PAIRING
    q, cmds = run(teleop, lambda k: new_pose, new_pose + 0.001, 2)
    assert [c.state for c in cmds] == [ENGAGED, ENGAGED]
    assert not any(e.kind.startswith("hold") for e in events)
    teleop.pair_again()  # the leader lags the new pose by 0.2 rad: a slow approach, never a step
    q, cmds = run(teleop, lambda k: np.zeros(7), new_pose * 0.5, 2)
    assert cmds[0].state == PAIRING and events[-1].kind == "approaching"
    assert max(np.max(np.abs(c.velocity)) for c in cmds) <= TeleopConfig().approach_speed_rad_s + 1e-12


def test_stale_sample_and_hardware_error_hold():
    events = []
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig(), notify=events.append)
    s = sample(np.zeros(7))
    assert teleop.step(s, np.zeros(7), 0).state == ENGAGED
    cmd = teleop.step(s, np.zeros(7), int(0.06e9))  # 60 ms old > 50 ms timeout
    assert cmd.state == HOLD and "60 ms" in cmd.reason and events[-1].kind == "hold_bus_lost"
    assert teleop.step(None, np.zeros(7), int(0.07e9)).state == HOLD
    cmd = teleop.step(sample(np.zeros(7), 3, {2: 0x04}), np.zeros(7), 3 * DT)
    assert cmd.state == HOLD and "overheating" in events[-1].message
    assert [e.kind for e in events].count("hold_bus_lost") == 1  # one notice per hold, not one per tick


def test_no_auto_repair_waits_for_resume():
    teleop = Teleoperator(identity_calibration(), LIMITS, TeleopConfig(auto_repair=False))
    teleop.step(sample(np.zeros(7)), np.zeros(7), 0)
    teleop.step(None, np.zeros(7), DT)
    assert teleop.step(sample(np.zeros(7), 2), np.zeros(7), 2 * DT).state == HOLD
    teleop.resume()
    assert teleop.step(sample(np.zeros(7), 3), np.zeros(7), 3 * DT).state == ENGAGED


def test_trigger_toggle_with_hysteresis():
    trig = Trigger(TriggerConfig(press_rad=0.35, release_rad=0.15), zero_rad=0.1)
    angles = [0.1, 0.4, 0.46, 0.44, 0.46, 0.3, 0.2, 0.1, 0.5, 0.2]  # chatter around 0.45 must not retrigger
    events = [trig.update(a, k * 1000) for k, a in enumerate(angles)]
    fired = [(e.t_ns, e.kind) for e in events if e]
    assert fired == [(2000, "start"), (8000, "stop")]
    assert not trig.recording


def test_trigger_hold_mode_and_bad_config():
    trig = Trigger(TriggerConfig(mode="hold", direction=-1))
    kinds = [e.kind for e in (trig.update(a, k) for k, a in enumerate([0, -0.5, -0.3, -0.1])) if e]
    assert kinds == ["start", "stop"]
    with pytest.raises(ValueError, match="release_rad"):
        Trigger(TriggerConfig(press_rad=0.1, release_rad=0.2))
    with pytest.raises(ValueError, match="mode"):
        Trigger(TriggerConfig(mode="latch"))
