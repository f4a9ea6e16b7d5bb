"""Calibrate the exoskeleton leader arm at a known posture and save the joint mapping (JSON).

Also the Hydra side of the ``exoskeleton`` package (which itself imports nothing from tactic_data):
registers the ``exo`` config group's schema, adapts the Gen3 limits into :class:`RobotLimits`, and wraps
the ``tactic bench exo`` benchmark.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from exoskeleton.config import ExoConfig
from tactic_data.stage import QUIET, hydra_stage, register_schema

log = logging.getLogger(__name__)

register_schema("exo_schema", ExoConfig, group="exo")


def gen3_limits():
    """The Gen3's position (soft for continuous joints) and velocity limits as exoskeleton RobotLimits."""
    from exoskeleton.teleop import RobotLimits
    from tactic_data.robot import gen3

    lower, upper = gen3.position_limits()
    return RobotLimits(lower, upper, gen3.velocity_limits(), continuous=gen3.CONTINUOUS)


@dataclass
class ExoCalibrateConfig:
    exo: ExoConfig = field(default_factory=ExoConfig)  # bus and build of the leader arm (conf/exo/*.yaml)
    posture: list[float] = field(default_factory=lambda: [0.0] * 7)  # robot joint angles (rad) the exoskeleton is held at
    samples: int = 100  # readings averaged for the offsets
    max_spread_rad: float = 0.01  # refuse if any joint moved more than this during the readings
    out: str = "exo_calibration.json"  # where to write the calibration


def circular_mean(angles: np.ndarray) -> np.ndarray:
    """(N, J) angles -> (J,) mean direction (no trouble at +-pi)."""
    return np.arctan2(np.sin(angles).mean(0), np.cos(angles).mean(0))


@hydra_stage("exo-calibrate", ExoCalibrateConfig, config_name="exo_calibrate")
def run(cfg: ExoCalibrateConfig) -> int:
    from tqdm import tqdm

    from exoskeleton import ExoBus, ExoCalibration
    from exoskeleton.calibration import wrap_angle

    if cfg.samples < 1:
        raise ValueError(f"samples must be >= 1, got {cfg.samples}")
    lo, hi = gen3_limits().lower, gen3_limits().upper
    posture = np.asarray(cfg.posture, dtype=float)
    if posture.shape != (7,) or np.any(posture < lo) or np.any(posture > hi):
        raise ValueError(f"posture must be 7 joint angles inside the Gen3 limits, got {cfg.posture}")
    with ExoBus(cfg.exo.bus) as bus:
        readings = [bus.read() for _ in tqdm(range(cfg.samples), desc="reading exoskeleton", unit="sample")]
    joints = np.stack([r.joints for r in readings])
    trigger = np.array([[r.trigger] for r in readings])
    mean = circular_mean(joints)
    spread = np.max(np.abs(wrap_angle(joints - mean)), axis=0)
    if np.any(spread > cfg.max_spread_rad):
        j = int(np.argmax(spread))
        raise RuntimeError(f"exoskeleton moved during calibration: joint {j + 1} varied by {spread[j]:.4f} rad "
                           f"(> {cfg.max_spread_rad}); hold it still at the posture and retry")
    if any(r.hardware_errors for r in readings):
        raise RuntimeError(f"servo hardware error during calibration: {readings[-1].hardware_errors}")
    cal = ExoCalibration.from_posture(mean, float(circular_mean(trigger)[0]), posture,
                                      cfg.exo.joint_directions, cfg.exo.joint_scales)
    path = cal.save(cfg.out)
    ExoCalibration.load(path)  # what we wrote must read back
    check = cal.to_robot(mean) - posture
    print(f"exoskeleton calibration written to {path}")
    for j, jc in enumerate(cal.joints):
        print(f"  joint {j + 1}: offset {jc.offset_rad:+.4f} rad  direction {jc.direction:+d}  scale {jc.scale:.3f}"
              f"  (spread {spread[j]:.4f} rad)")
    print(f"  trigger released at {cal.trigger_zero_rad:+.4f} rad; max residual {np.max(np.abs(check)):.2e} rad")
    return 0


main = run


# ---------------------------------------------------------------------------------------------------------
# tactic bench exo


@dataclass
class ExoBenchConfig:
    reads: int = 2000  # timed GroupSyncRead cycles
    baud_rate: int = 4_000_000  # bus speed the bus is opened at
    return_delay_time: int = 0  # Return Delay Time register the bus sets (x2 us)
    pair_offset_rad: float = 0.5  # paired-start check: exoskeleton this far from the robot on joint 2
    stream_rate_hz: float = 250.0  # background reader rate measured (exo.read_rate_hz's default)
    stream_seconds: float = 2.0  # how long the background reader is measured


@hydra_stage("exo", ExoBenchConfig, hydra_overrides=QUIET)
def bench(cfg: ExoBenchConfig) -> int:
    from exoskeleton.bench import run_benchmark
    from tactic_data.bench import emit

    if cfg.reads < 10 or cfg.stream_seconds <= 0 or cfg.stream_rate_hz <= 0:
        raise ValueError(f"reads must be >= 10, stream_seconds and stream_rate_hz > 0 (got reads={cfg.reads}, "
                         f"stream_seconds={cfg.stream_seconds}, stream_rate_hz={cfg.stream_rate_hz})")

    emit(run_benchmark(cfg.reads, cfg.baud_rate, cfg.return_delay_time, cfg.pair_offset_rad, gen3_limits(),
                       cfg.stream_rate_hz, cfg.stream_seconds))
    return 0


bench_main = bench
