"""Benchmark: the skin driver against the 4-board emulator — rate, counts, latency, CPU, faults, fuzz, calibration."""

from __future__ import annotations

import os
from dataclasses import dataclass

from tactic_data.stage import QUIET, hydra_stage


@dataclass
class SkinBenchConfig:
    duration_s: float = 60.0  # soak length at full rate (4 boards x 800 Hz)
    realtime_priority: int = 0  # >0: run the driver thread SCHED_FIFO at this priority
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
    emit(figures)
    return 0


main = run
