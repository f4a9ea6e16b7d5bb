"""Figures of ``tactic bench exo``: bus rate against the emulator, what each fault gives, paired start.

The emulator runs in its own process (``python -m exoskeleton.emulator``) so the timed client has the
interpreter to itself, as with real servos. The Hydra wrapper is ``tactic_data.exo_stage.bench``.
"""

from __future__ import annotations

import os
import time

import numpy as np

from exoskeleton import protocol as p
from exoskeleton.bus import ExoBus, ExoReadError
from exoskeleton.calibration import ExoCalibration
from exoskeleton.config import ExoBusConfig, TeleopConfig
from exoskeleton.emulator import EmulatorProcess
from exoskeleton.stream import ExoStream
from exoskeleton.teleop import ENGAGED, HOLD, RobotLimits, Teleoperator


def identity_calibration() -> ExoCalibration:
    return ExoCalibration.from_posture([0.0] * 7, 0.0, [0.0] * 7, [1] * 7, [1.0] * 7)


def simulate_paired_start(limits: RobotLimits, offset_rad: float, joint: int = 1, ticks: int = 400,
                          cfg: TeleopConfig | None = None) -> dict:
    """Robot at q0, exoskeleton ``offset_rad`` away on ``joint``: integrate the commands until engaged."""
    cfg = cfg or TeleopConfig()
    teleop = Teleoperator(identity_calibration(), limits, cfg)
    from exoskeleton.bus import ExoSample

    q = np.zeros(7)
    exo = np.zeros(7)
    exo[joint] = offset_rad
    dt_ns = int(1e9 / cfg.rate_hz)
    steps, approach_steps, engaged_at = [], [], None
    for k in range(ticks):
        t = k * dt_ns
        cmd = teleop.step(ExoSample(t, k, exo, np.zeros(7), 0.0), q, t)
        step = cmd.velocity / cfg.rate_hz
        steps.append(np.max(np.abs(step)))
        if cmd.state != ENGAGED:
            approach_steps.append(steps[-1])
        q = q + step
        if cmd.state == ENGAGED and engaged_at is None:
            engaged_at = k
    return {"offset_rad": offset_rad, "joint": joint + 1,
            "approach_max_step_rad": float(max(approach_steps, default=0.0)),
            "approach_step_bound_rad": cfg.approach_speed_rad_s / cfg.rate_hz,
            "max_step_rad": float(max(steps)), "command_step_bound_rad": cfg.max_command_step_rad, "engaged_after_s": None if engaged_at is None else engaged_at / cfg.rate_hz,
            "final_error_rad": float(np.max(np.abs(q - exo)))}


def sync_read_wire_ms(n_servos: int, baud_rate: int, data_length: int = 8) -> float:
    """Bytes on the wire of one GroupSyncRead (instruction + every status packet) at ``baud_rate``, in ms:
    the floor of a cycle on real servos with Return Delay Time 0 (the emulator takes this time too)."""
    instr = p.build_packet(p.BROADCAST_ID, p.INST_SYNC_READ, bytes([128, 0, data_length, 0]) + bytes(n_servos))
    status = p.build_status(1, 0, bytes(data_length))
    return 1e3 * 10 * (len(instr) + n_servos * len(status)) / baud_rate


def _good_read(bus: ExoBus, tries: int = 5):
    """A sample from a healthy bus; on a loaded machine the emulator can miss a packet timeout now and then."""
    for k in range(tries):
        try:
            return bus.read()
        except ExoReadError:
            if k == tries - 1:
                raise
            time.sleep(0.01)


def live_paired_start(emu: EmulatorProcess, bus: ExoBus, limits: RobotLimits, offset_rad: float, joint: int = 1,
                      max_ticks: int = 600) -> dict:
    """Paired start through the real bus: the emulated exoskeleton ``offset_rad`` from the robot on ``joint``.

    Each 40 Hz tick reads the bus, steps the teleoperator on that sample and integrates the commanded
    velocity into the (kinematic) robot; records the largest per-tick step before and after engaging.
    """
    cfg = TeleopConfig()
    exo = np.full(8, 0.05)
    exo[joint] += offset_rad
    emu.command({"angles": exo.tolist()})
    teleop = Teleoperator(identity_calibration(), limits, cfg)
    q = np.full(7, 0.05)
    approach, engaged_steps, engaged_at = [], [], None
    for k in range(max_ticks):
        s = _good_read(bus)
        cmd = teleop.step(s, q, s.t_ns)
        step = cmd.velocity / cfg.rate_hz
        (engaged_steps if cmd.state == ENGAGED else approach).append(float(np.max(np.abs(step))))
        q = q + step
        if cmd.state == ENGAGED:
            engaged_at = k if engaged_at is None else engaged_at
            if k - engaged_at >= 20:
                break
    bound = cfg.approach_speed_rad_s / cfg.rate_hz
    max_step = max(approach + engaged_steps)
    return {"offset_rad": offset_rad, "joint": joint + 1, "ticks": k + 1,
            "engaged_after_s": None if engaged_at is None else engaged_at / cfg.rate_hz,
            "approach_max_step_rad": max(approach, default=0.0), "approach_step_bound_rad": bound,
            "max_step_rad": max_step, "command_step_bound_rad": cfg.max_command_step_rad,
            "within_bounds": bool(max(approach, default=0.0) <= bound + 1e-12
                                  and max_step <= cfg.max_command_step_rad + 1e-12),
            "final_error_rad": float(np.max(np.abs(q - exo[:7])))}


def _fault_case(emu: EmulatorProcess, bus: ExoBus, teleop: Teleoperator, fault: dict, clear: dict | None) -> dict:
    good = _good_read(bus)
    teleop.step(good, good.joints, good.t_ns)
    emu.command(fault)
    out: dict = {"fault": fault["fault"]}
    try:
        sample = bus.read()
    except ExoReadError as exc:
        out["bus_error"] = exc.kind
        out["sdk_result"] = exc.result
        out["sdk_message"] = exc.detail
        t = bus.clock() + int(0.1e9)  # the next control tick without a fresh sample
        cmd = teleop.step(good, good.joints, t)
        out["diagnosis"] = {k: v for k, v in bus.diagnose().items() if v != "ok"}
    else:
        out["hardware_errors"] = sample.hardware_errors
        cmd = teleop.step(sample, sample.joints, sample.t_ns)
    out["teleop_state"] = cmd.state
    out["commanded_speed_max"] = float(np.max(np.abs(cmd.velocity)))
    out["hold_reason"] = cmd.reason
    out["holds"] = bool(cmd.state == HOLD and not np.any(cmd.velocity))
    if clear:
        emu.command(clear)
    return out


def run_benchmark(reads: int, baud_rate: int, return_delay_time: int, pair_offset_rad: float,
                  limits: RobotLimits, stream_rate_hz: float = 250.0, stream_seconds: float = 2.0) -> dict:
    figures: dict = {"bench": "exo", "cpu_count": os.cpu_count(), "baud_rate": baud_rate}
    with EmulatorProcess(angles=[0.05] * 8, extra_args=["--trajectory", "sine"]) as emu:
        cfg = ExoBusConfig(port=emu.port, baud_rate=baud_rate, return_delay_time=return_delay_time)
        with ExoBus(cfg) as bus:
            ms = np.empty(reads)
            t_start = time.perf_counter()
            for i in range(reads):
                t0 = time.perf_counter()
                try:
                    bus.read()
                except ExoReadError:  # counted by the bus (read_failures); the rate includes the time lost
                    pass
                ms[i] = (time.perf_counter() - t0) * 1e3
            wall = time.perf_counter() - t_start
            figures.update({
                "reads": reads, "read_rate_hz": round(reads / wall, 1),
                "wire_time_per_read_ms": round(sync_read_wire_ms(len(bus.ids), baud_rate), 3),
                "read_p50_ms": round(float(np.percentile(ms, 50)), 3),
                "read_p99_ms": round(float(np.percentile(ms, 99)), 3),
                "read_failures": bus.counters.failures,
            })
            with ExoStream(bus, stream_rate_hz) as stream:  # the background reader at its configured rate
                time.sleep(stream_seconds)
                h0, c0 = stream.health(), time.process_time()
                t0 = time.monotonic()
                time.sleep(stream_seconds)
                h1, c1 = stream.health(), time.process_time()
                dt = time.monotonic() - t0
            samples = stream.drain()
            gaps = np.diff([smp.t_ns for smp in samples]) / 1e6
            figures["stream"] = {"rate_hz_configured": stream_rate_hz,
                                 "rate_hz": round((h1.samples - h0.samples) / dt, 1),
                                 "client_cpu_pct_of_one_core": round(100 * (c1 - c0) / dt, 1),
                                 "failures": h1.failures, "interval_p99_ms": round(float(np.percentile(gaps, 99)), 3),
                                 "timestamps_increasing": bool(np.all(gaps > 0))}
            n = cfg.retries + 1  # enough to defeat every retry of one read
            teleop = Teleoperator(identity_calibration(), limits, TeleopConfig(pair_tolerance_rad=1.0))
            figures["faults"] = [
                _fault_case(emu, bus, teleop, {"fault": "timeout", "ids": [3], "count": n}, None),
                _fault_case(emu, bus, teleop, {"fault": "crc", "ids": [3], "count": n}, None),
                _fault_case(emu, bus, teleop, {"fault": "missing", "id": 3}, {"restore": 3}),
                _fault_case(emu, bus, teleop, {"fault": "hardware_error", "id": 5, "bits": 32}, None),
            ]
            bus.reboot(5)
            figures["recovered_after_faults"] = not _good_read(bus).hardware_errors
            figures["faults_all_hold"] = all(f["holds"] for f in figures["faults"])
            figures["bus_counters"] = dict(vars(bus.counters))
            figures["paired_start_live"] = live_paired_start(emu, bus, limits, pair_offset_rad)
    figures["paired_start"] = simulate_paired_start(limits, pair_offset_rad)
    figures["summary"] = {
        "read_rate_hz": figures["read_rate_hz"], "stream_rate_hz": figures["stream"]["rate_hz"],
        "rate_at_least_200hz": bool(min(figures["read_rate_hz"], figures["stream"]["rate_hz"]) >= 200),
        "fault_sdk_errors": {f["fault"]: (f"{f['bus_error']} ({f['sdk_result']})" if "bus_error" in f
                                          else "status alert bit, Hardware Error Status read") for f in figures["faults"]},
        "faults_all_hold": figures["faults_all_hold"],
        "paired_start_max_step_rad": figures["paired_start_live"]["max_step_rad"],
        "paired_start_within_bounds": bool(figures["paired_start_live"]["within_bounds"]
                                           and figures["paired_start"]["approach_max_step_rad"]
                                           <= figures["paired_start"]["approach_step_bound_rad"] + 1e-12),
    }
    return figures
