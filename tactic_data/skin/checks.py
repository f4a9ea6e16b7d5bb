"""Measurements behind `tactic bench skin` and the skin tests: soak, fault detection, fuzzing, calibration.

Each function runs real components (emulator, driver, sockets on loopback) and returns plain figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np

from tactic_data.skin import packet as pk
from tactic_data.skin.calibration import SkinCalibration
from tactic_data.skin.config import SkinDriverConfig
from tactic_data.skin.driver import PadStatus, SkinDriver
from tactic_data.skin.emulator import SkinEmulator, random_calibration
from tactic_data.skin.fuzz import fuzz_stream
from tactic_data.skin.layout import BOARDS, N_PADS


def soak(duration_s: float, cfg: SkinDriverConfig | None = None, seed: int = 0) -> dict:
    """The emulator (its own process) at full rate for ``duration_s`` into the driver (this process)."""
    cfg = replace(cfg or SkinDriverConfig(), bind_host="127.0.0.1", bind_port=0)
    cal = random_calibration(seed)
    with SkinDriver(cfg, cal) as drv:
        proc = subprocess.Popen([sys.executable, "-m", "tactic_data.skin", "--port", str(drv.address[1]),
                                 "--duration", str(duration_s), "--seed", str(seed)],
                                stdout=subprocess.PIPE, text=True)
        proc.stdout.readline()
        state0, proc_cpu0, wall0 = drv.state(), time.process_time(), time.monotonic()
        frames = []
        while proc.poll() is None:  # collect frames as the recorder would (the driver keeps `history` only)
            time.sleep(0.2)
            frames += drv.drain()
        proc_cpu, wall = time.process_time() - proc_cpu0, time.monotonic() - wall0
        sent = json.loads(proc.stdout.read().strip().splitlines()[-1])
        time.sleep(3 * cfg.reorder_window_s + 0.05)  # let the last packets and gap timers settle
        state = drv.state()
        frames += drv.drain()
    ts = np.array([f.t_ns for f in frames], dtype=np.int64)
    # every frame from the first to the last one with all boards streaming, skipping 0.5 s of start-up
    live = np.flatnonzero([np.all(f.board_age_ms < 20) for f in frames])
    tl = ts[live[0]:live[-1] + 1] if live.size else ts[:0]
    tl = tl[tl > tl[0] + int(0.5e9)] if tl.size else tl
    intervals = np.diff(tl) / 1e6
    received = [b.received for b in state.boards.values()]
    lat = drv.latency_ms()
    blat = drv.board_clock_latency_ms()
    cpu = (state.cpu_s - state0.cpu_s) / max(1e-9, state.wall_s - state0.wall_s)
    rate = (tl.size - 1) / ((tl[-1] - tl[0]) / 1e9) if tl.size > 1 else 0.0
    return {
        "duration_s": duration_s,
        "realtime_priority": cfg.realtime_priority,
        "realtime_granted": drv.realtime,
        "emulator_rate_hz_per_board": round(min(sent["sent"]) / duration_s, 1),
        "publish_rate_hz": round(float(rate), 3),
        "publish_rate_error_pct": round(float(100 * abs(rate - cfg.publish_hz) / cfg.publish_hz), 3),
        "publish_interval_p99_ms": round(float(np.percentile(intervals, 99)), 3) if intervals.size else None,
        "publish_interval_max_ms": round(float(intervals.max()), 3) if intervals.size else None,
        "overruns": state.overruns,
        "sent": sent["sent"],
        "received": received,
        "lost": [b.lost for b in state.boards.values()],
        "counts_match": sent["sent"] == received,
        "latency_recv_to_publish_p99_ms": round(float(np.percentile(lat, 99)), 3),
        "latency_board_to_publish_p50_ms": round(float(np.percentile(blat, 50)), 3),
        "latency_board_to_publish_p99_ms": round(float(np.percentile(blat, 99)), 3),
        "driver_cpu_pct_of_one_core": round(100 * cpu, 2),  # the driver thread's CPU time / wall time
        "process_cpu_pct_of_one_core": round(100 * proc_cpu / wall, 2),  # this process (driver + collector)
        "frames": len(frames),
        "timestamps_monotonic": bool(np.all(np.diff(ts) > 0)),
    }


FAULTS = {
    # name: (inject(emulator), flag expected, pads checked)
    "packet_loss": (lambda e: e.faults.loss.update({1: 0.3}), PadStatus.PACKET_LOSS, BOARDS[1].pads),
    "reordering": (lambda e: e.faults.reorder.update({2: 0.3}), PadStatus.REORDERED, BOARDS[2].pads),
    "duplicates": (lambda e: e.faults.duplicate.update({0: 0.3}), PadStatus.DUPLICATE, BOARDS[0].pads),
    "dead_board": (lambda e: e.faults.dead.add(3), PadStatus.DISCONNECTED, BOARDS[3].pads),
    "stuck_channel": (lambda e: e.faults.stuck.update({(2, 1): 1234}), PadStatus.INACTIVE, (BOARDS[2].pads[1],)),
    "low_battery": (lambda e: e.faults.battery_mv.update({1: 3300}), PadStatus.LOW_BATTERY, BOARDS[1].pads),
    "garbage": (lambda e: e.faults.garbage.update({0: 0.5}), PadStatus.CORRUPT, BOARDS[0].pads),
}


def fault_detection(names=tuple(FAULTS), timeout_s: float = 1.0, seed: int = 0) -> dict:
    """Inject each fault into a clean stream; time from injection to the flag in a published frame."""
    cfg = SkinDriverConfig(bind_port=0, flag_hold_s=0.1)
    cal = random_calibration(seed)
    out = {}
    with SkinDriver(cfg, cal) as drv, SkinEmulator(drv.address, cal, seed=seed) as emu:
        for name in names:
            inject, flag, pads = FAULTS[name]
            emu.faults.clear()
            _wait_clean(drv, 2.0)
            clean = drv.latest()
            t0 = time.monotonic_ns()
            inject(emu)
            hit = None
            while time.monotonic_ns() - t0 < timeout_s * 1e9 and hit is None:
                time.sleep(0.002)
                for f in drv.drain():
                    if f.t_ns > t0 and np.all(f.status[list(pads)] & int(flag)):
                        hit = f
                        break
            emu.faults.clear()
            out[name] = {"flag": flag.name, "detected": hit is not None,
                         "latency_ms": None if hit is None else round((hit.t_ns - t0) / 1e6, 1),
                         "clean_before": bool(clean is not None and not np.any(clean.status & int(flag)))}
    return out


def _wait_clean(drv: SkinDriver, timeout_s: float) -> None:
    bad = int(~PadStatus.UNTARED & 0xFFFF)
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        f = drv.latest()
        if f is not None and not np.any(f.status & bad):
            drv.drain()
            return
        time.sleep(0.01)
    raise RuntimeError(f"skin stream did not become clean within {timeout_s} s: {drv.latest().status}")


def fuzz(count: int = 100_000, seed: int = 0, valid_ticks: int = 2000) -> dict:
    """Feed ``count`` invalid datagrams interleaved with a clean stream through ingest/publish (no socket).

    Compares every published frame with the same clean stream fed alone: forces and raw must be equal.
    """
    cal = random_calibration(seed)
    rng = np.random.default_rng(seed)
    forces = rng.uniform(0, 15, (valid_ticks, N_PADS))
    raws = np.clip(np.rint(cal.raw(forces) + 2 * rng.standard_normal(forces.shape)), 0, pk.ADC_MAX).astype(int)
    valid = [[pk.encode(pk.Packet(b.board_id, t, t * 1250, 4000, tuple(int(raws[t, p]) for p in b.pads)))
              for b in BOARDS] for t in range(valid_ticks)]
    flat = [d for tick in valid for d in tick]
    addrs = [("10.0.0.%d" % (10 + b.board_id), 4000) for b in BOARDS]
    bad = list(fuzz_stream(flat, count, seed))
    per_tick = -(-count // valid_ticks)

    def run(with_fuzz: bool):
        drv = SkinDriver(SkinDriverConfig(), cal, clock=lambda: 0)
        frames, accepted_bad, k = [], 0, 0
        for t in range(valid_ticks):
            now = t * 1_250_000
            for b, d in enumerate(valid[t]):
                drv.ingest(d, addrs[b], now)
            if with_fuzz:
                for kind, d in bad[k:k + per_tick]:
                    addr = ("10.9.9.9", 1) if kind == "foreign" else addrs[int(rng.integers(0, 4))]
                    accepted_bad += drv.ingest(d, addr, now)
                k += per_tick
            if t % 8 == 7:
                frames.append(drv.publish(now))
        return drv, frames, accepted_bad

    t0 = time.perf_counter()
    drv_f, frames_f, accepted = run(True)
    elapsed = time.perf_counter() - t0
    drv_c, frames_c, _ = run(False)
    mask = int(~PadStatus.CORRUPT & 0xFFFF)
    wrong = sum(not (np.array_equal(a.forces, b.forces, equal_nan=True) and np.array_equal(a.raw, b.raw, equal_nan=True)
                     and np.array_equal(a.status & mask, b.status & mask)) for a, b in zip(frames_f, frames_c))
    return {"fuzz_packets": count, "accepted_invalid": int(accepted), "dropped": sum(drv_f.dropped.values()),
            "dropped_by_reason": dict(sorted(drv_f.dropped.items())), "wrong_frames": int(wrong),
            "frames_compared": len(frames_c), "crashes": 0, "seconds": round(elapsed, 2),
            "valid_received": sum(b.c.received for b in drv_f.boards.values()),
            "valid_sent": valid_ticks * len(BOARDS)}
