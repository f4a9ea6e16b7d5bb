"""Benchmark: the skin driver against the 4-board emulator — rate, counts, latency, CPU, faults, fuzz, calibration."""

from __future__ import annotations

import os
from dataclasses import dataclass

from tactic_data.stage import QUIET, hydra_stage


@dataclass
class SkinBenchConfig:
    duration_s: float = 60.0  # soak length at full rate (4 boards x 800 Hz)
    realtime_priority: int = 10  # >0: the driver thread SCHED_FIFO at this priority, as conf/skin/hardware.yaml (0: normal)
    fuzz_packets: int = 100_000  # random/mutated datagrams fed through the driver
    faults: bool = True  # run the fault-detection checks
    calibration: bool = True  # run the calibration-recovery check (emulated Nano25 procedure)
    seed: int = 0


@hydra_stage("skin", SkinBenchConfig, hydra_overrides=QUIET)
def run(cfg: SkinBenchConfig) -> int:
    import numpy as np

    from tactic_data.bench import emit
    from tactic_data.skin.calibrate import SkinCalibrateConfig, collect_pairs
    from tactic_data.skin.calibration import SkinCalibration
    from tactic_data.skin.checks import fault_detection, fuzz, soak
    from tactic_data.skin.config import SkinDriverConfig

    if not cfg.duration_s >= 1.0:
        raise ValueError(f"duration_s must be at least 1 s (the first 0.5 s of the soak are start-up), got {cfg.duration_s}")
    if cfg.fuzz_packets < 0:
        raise ValueError(f"fuzz_packets must be >= 0, got {cfg.fuzz_packets}")
    figures = {"bench": "skin", "cpu_count": os.cpu_count(), "load_avg_1min": round(os.getloadavg()[0], 2)}
    figures["soak"] = soak(cfg.duration_s, SkinDriverConfig(realtime_priority=cfg.realtime_priority), cfg.seed)
    if cfg.faults:
        figures["faults"] = fault_detection(seed=cfg.seed)
        figures["faults_all_within_100ms"] = all(
            f["detected"] and f["latency_ms"] <= 100 for f in figures["faults"].values())
    if cfg.fuzz_packets:
        figures["fuzz"] = fuzz(cfg.fuzz_packets, cfg.seed)
    if cfg.calibration:
        ccfg = SkinCalibrateConfig(seed=cfg.seed)
        channel, raw, force, truth = collect_pairs(ccfg)
        cal = SkinCalibration.fit(channel, raw, force)
        err = 100 * np.abs(cal.gain / truth.gain - 1)
        figures["calibration_gain_error_max_pct"] = round(float(err.max()), 3)
        figures["calibration_gain_error_mean_pct"] = round(float(err.mean()), 3)
    figures["load_avg_1min_end"] = round(os.getloadavg()[0], 2)
    figures["summary"] = summarise(figures)
    emit(figures)
    return 0


main = run


def summarise(f: dict) -> dict:
    """The issue's acceptance figures in one place, each with whether it is met."""
    s = f["soak"]
    out = {
        "publish_rate_hz": s["publish_rate_hz"], "rate_within_1pct": bool(s["publish_rate_error_pct"] <= 1.0),
        "sent_total": sum(s["sent"]), "received_total": sum(s["received"]), "lost_total": sum(s["lost"]),
        "no_packet_lost": bool(s["counts_match"] and not any(s["lost"])),
        # packet-to-publish: board timestamp (taken as the packet is sent) to the frame that used it
        "latency_p99_ms": s["latency_board_to_publish_p99_ms"],
        "latency_p99_within_15ms": bool(s["latency_board_to_publish_p99_ms"] <= 15.0),
        "driver_cpu_pct_of_one_core": s["driver_cpu_pct_of_one_core"],
        "driver_cpu_within_10pct": bool(s["driver_cpu_pct_of_one_core"] <= 10.0),
    }
    if "faults" in f:
        lat = [v["latency_ms"] for v in f["faults"].values() if v["latency_ms"] is not None]
        out["fault_flag_latency_max_ms"] = max(lat, default=None)
        out["faults_all_within_100ms"] = bool(f["faults_all_within_100ms"])
    if "fuzz" in f:
        z = f["fuzz"]
        out["fuzz_packets"] = z["fuzz_packets"]
        out["fuzz_ok"] = bool(z["accepted_invalid"] == 0 and z["wrong_frames"] == 0 and z["crashes"] == 0)
    if "calibration_gain_error_max_pct" in f:
        out["calibration_gain_error_max_pct"] = f["calibration_gain_error_max_pct"]
        out["calibration_within_2pct"] = bool(f["calibration_gain_error_max_pct"] <= 2.0)
    return out
