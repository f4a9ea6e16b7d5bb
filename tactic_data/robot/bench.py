"""Benchmark: BatchedKinematics for a batch of configurations vs. the equivalent Pinocchio loop."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from tactic_data.stage import QUIET, hydra_stage


@dataclass
class KinematicsBenchConfig:
    batch: int = 800  # configurations per call (N x H of a planner step)
    repeats: int = 200  # timed calls of the batched implementation
    pinocchio_repeats: int = 5  # timed calls of the Pinocchio loop (each loops over `batch`)
    dtype: str = "float32"  # float32 or float64
    threads: int = 1  # torch intra-op threads (one is fastest for these small ops on 2 cores)
    seed: int = 0


@hydra_stage("kinematics", KinematicsBenchConfig, hydra_overrides=QUIET)
def run(cfg: KinematicsBenchConfig) -> dict:
    import torch

    from tactic_data.bench import emit
    from tactic_data.benchmark import percentiles, time_calls
    from tactic_data.robot import BatchedKinematics, Kinematics, gen3

    if cfg.dtype not in ("float32", "float64"):
        raise ValueError(f"dtype must be float32 or float64, got {cfg.dtype!r}")
    torch.set_num_threads(cfg.threads)
    dtype = getattr(torch, cfg.dtype)
    lo, hi = gen3.position_limits()
    q = np.random.default_rng(cfg.seed).uniform(lo, hi, size=(cfg.batch, gen3.N_JOINTS))
    qt = torch.tensor(q, dtype=dtype)
    batched = BatchedKinematics(dtype=dtype)
    with torch.inference_mode():
        t_batched = time_calls(lambda: batched(qt), cfg.repeats)
    kin = Kinematics()
    t_pin = time_calls(lambda: [kin.compute(qi) for qi in q], cfg.pinocchio_repeats, warmup=1)
    figures = {
        "bench": "kinematics",
        "batch": cfg.batch,
        "dtype": cfg.dtype,
        "torch_threads": cfg.threads,
        "cpu_count": os.cpu_count(),
        "what": "tool pose + tool Jacobian + 22 taxel positions, normals and 3x7 Jacobians",
        **percentiles(t_batched, "batched"),
        "pinocchio_loop_median_ms": round(float(np.median(t_pin)), 3),
    }
    figures["speedup_vs_pinocchio"] = round(figures["pinocchio_loop_median_ms"] / figures["batched_p50_ms"], 1)
    emit(figures)
    return 0


main = run
