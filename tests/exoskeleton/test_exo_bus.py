"""ExoBus + ExoStream on the emulator: samples, retries, counters, and faults surfaced (never zeros)."""

import itertools
import time

import numpy as np
import pytest
from dynamixel_sdk import COMM_RX_CORRUPT, COMM_RX_TIMEOUT

from exoskeleton import (ENGAGED, HOLD, ExoBus, ExoBusConfig, ExoBusError, ExoCalibration, ExoReadError,
                         ExoStream, RobotLimits, TeleopConfig, Teleoperator)
from exoskeleton import control_table as ct

LIMITS = RobotLimits(np.full(7, -3.0), np.full(7, 3.0), np.full(7, 1.3))


def identity():
    return ExoCalibration.from_posture([0.0] * 7, 0.0, [0.0] * 7, [1] * 7, [1.0] * 7)


def test_connect_configures_servos_and_reads_timestamped_samples(emulator):
    clock = itertools.count(1_000_000, 1000)  # an injected clock (e.g. simulation time), ns
    with ExoBus(ExoBusConfig(port=emulator.port), clock=lambda: next(clock)) as bus:
        assert all(emulator.servo(i).get("return_delay_time") == 0 for i in range(1, 9))
        assert all(emulator.servo(i).get("torque_enable") == 0 for i in range(1, 9))
        samples = [bus.read() for _ in range(20)]
    t = [s.t_ns for s in samples]
    assert t == sorted(t) and len(set(t)) == len(t) and all(isinstance(x, int) for x in t)
    np.testing.assert_allclose(samples[-1].joints, 0.1 * np.arange(7), atol=ct.RAD_PER_TICK)
    assert samples[-1].trigger == pytest.approx(0.7, abs=ct.RAD_PER_TICK)
    assert [s.seq for s in samples] == list(range(1, 21))


def test_trigger_spring_writes_goal_and_torque_registers(emulator):
    cfg = ExoBusConfig(port=emulator.port, trigger_spring_current=120, trigger_spring_position=2000)
    with ExoBus(cfg):
        trig = emulator.servo(8)
        assert (trig.get("operating_mode"), trig.get("goal_current"), trig.get("goal_position"),
                trig.get("torque_enable")) == (5, 120, 2000, 1)


def test_connect_names_a_missing_or_wrong_servo(emulator):
    emulator.remove_servo(5)
    with pytest.raises(ExoBusError, match="id 5: no answer"):
        ExoBus(ExoBusConfig(port=emulator.port, retries=0)).connect()
    emulator.restore_servo(5)
    with pytest.raises(ExoBusError, match="id 8: model 1190"):
        ExoBus(ExoBusConfig(port=emulator.port, trigger_model=ct.MODEL_XC330_M288)).connect()
    with pytest.raises(ExoBusError, match="cannot open"):
        ExoBus(ExoBusConfig(port="/dev/nonexistent-tty")).connect()


def test_transient_fault_is_retried_and_counted(emulator):
    with ExoBus(ExoBusConfig(port=emulator.port, retries=2)) as bus:
        emulator.inject_crc_error(ids=[2], count=2)
        sample = bus.read()  # third attempt succeeds
        assert sample.seq == 1
        assert (bus.counters.corrupt, bus.counters.retries, bus.counters.failures) == (2, 2, 0)


@pytest.mark.parametrize("fault, kind", [("timeout", "timeout"), ("crc", "corrupt"), ("missing", "timeout")])
def test_persistent_fault_raises_and_teleop_holds(emulator, fault, kind):
    events = []
    with ExoBus(ExoBusConfig(port=emulator.port, retries=1)) as bus:
        teleop = Teleoperator(identity(), LIMITS, TeleopConfig(pair_tolerance_rad=1.0), notify=events.append)
        good = bus.read()
        assert teleop.step(good, good.joints, good.t_ns).state == ENGAGED
        {"timeout": lambda: emulator.inject_timeout(ids=[3], count=-1),
         "crc": lambda: emulator.inject_crc_error(ids=[3], count=-1),
         "missing": lambda: emulator.remove_servo(3)}[fault]()
        with pytest.raises(ExoReadError) as err:
            bus.read()
        assert err.value.kind == kind and bus.counters.failures == 1
        assert err.value.result == {"timeout": COMM_RX_TIMEOUT, "corrupt": COMM_RX_CORRUPT}[kind]
        if fault != "crc":
            assert bus.diagnose()[3] != "ok" and bus.diagnose()[2] == "ok"
        # The controller's next tick only has the old sample: it must hold, not reuse it as fresh.
        cmd = teleop.step(good, good.joints, good.t_ns + int(0.2e9))
        assert cmd.state == HOLD and not np.any(cmd.velocity) and events[-1].kind == "hold_bus_lost"
        emulator.clear_faults()
        assert bus.read().seq == 2


def test_hardware_error_is_reported_in_the_sample_and_holds(emulator):
    events = []
    with ExoBus(ExoBusConfig(port=emulator.port)) as bus:
        teleop = Teleoperator(identity(), LIMITS, TeleopConfig(pair_tolerance_rad=1.0), notify=events.append)
        s = bus.read()
        teleop.step(s, s.joints, s.t_ns)
        emulator.set_hardware_error(6, 0x20)
        s = bus.read()
        assert s.hardware_errors == {6: 0x20} and bus.counters.hardware_error_samples == 1
        cmd = teleop.step(s, s.joints, s.t_ns)
        assert cmd.state == HOLD and not np.any(cmd.velocity) and "overload" in events[-1].message
        bus.reboot(6)
        s = bus.read()
        assert s.hardware_errors == {}
        assert teleop.step(s, s.joints, s.t_ns).state == ENGAGED  # re-paired (within tolerance), no jump


def test_stream_reads_in_background_and_surfaces_failures(emulator):
    with ExoBus(ExoBusConfig(port=emulator.port, retries=0)) as bus, ExoStream(bus, rate_hz=200) as stream:
        deadline = time.monotonic() + 5
        while stream.health().samples < 20 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert stream.health().samples >= 20
        batch = stream.drain()
        assert len(batch) >= 20 and all(b.t_ns > a.t_ns for a, b in zip(batch, batch[1:]))
        emulator.remove_servo(7)
        while stream.health().consecutive_failures < 2 and time.monotonic() < deadline + 5:
            time.sleep(0.01)
        h = stream.health()
        assert h.consecutive_failures >= 2 and "timeout" in h.last_error and h.diagnosis[7] != "ok"
        last = stream.latest()
        assert last is not None and last.t_ns == h.last_ok_ns  # old sample keeps its old timestamp
        emulator.restore_servo(7)
        while stream.health().consecutive_failures and time.monotonic() < deadline + 10:
            time.sleep(0.01)
        assert stream.latest().t_ns > last.t_ns


def test_paired_start_through_the_bus_half_a_radian_away_stays_within_the_step_bounds():
    from exoskeleton.bench import live_paired_start
    from exoskeleton.emulator import EmulatorProcess

    with EmulatorProcess(angles=[0.0] * 8) as emu, ExoBus(ExoBusConfig(port=emu.port)) as bus:
        out = live_paired_start(emu, bus, LIMITS, 0.5, joint=3)
    cfg = TeleopConfig()
    assert out["approach_max_step_rad"] <= cfg.approach_speed_rad_s / cfg.rate_hz + 1e-12
    assert out["max_step_rad"] <= cfg.max_command_step_rad + 1e-12 and out["within_bounds"]
    assert out["engaged_after_s"] is not None and out["final_error_rad"] < 0.01


@pytest.mark.parametrize("block", [0.0, 0.002])
def test_reads_with_blocking_or_polling_serial_reads(emulator, block):
    with ExoBus(ExoBusConfig(port=emulator.port, read_block_s=block)) as bus:
        assert bus.port.ser.timeout == block  # 0: dynamixel_sdk's own busy poll
        samples = [bus.read() for _ in range(10)]
    np.testing.assert_allclose(samples[-1].joints, 0.1 * np.arange(7), atol=ct.RAD_PER_TICK)
