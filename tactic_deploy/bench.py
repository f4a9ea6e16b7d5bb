"""Benchmark: one MPPI planning step (N=100, H=8, kinematic costs) and the QP projection of 800 actions."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from tactic_data.stage import QUIET, hydra_stage


@dataclass
class MPPIBenchConfig:
    n_particles: int = 100  # N
    horizon: int = 8  # H
    contacts: int = 6  # pads pressed above F_safe in the planning-step case (0 = free space)
    projection_actions: int = 800  # actions in the projection case (N x H)
    projection_constraints: int = 6  # K of the projection case
    repeats: int = 200  # timed calls per case
    threads: int = 1  # torch intra-op threads of the planner (mppi.threads default)
    dtype: str = "float32"  # planner dtype
    seed: int = 0


def _planner(cfg: MPPIBenchConfig):
    from tactic_deploy.config import MPPIConfig
    from tactic_deploy.mppi import MPPI

    return MPPI(MPPIConfig(n_particles=cfg.n_particles, horizon=cfg.horizon, threads=cfg.threads, dtype=cfg.dtype,
                           seed=cfg.seed))


@hydra_stage("mppi", MPPIBenchConfig, hydra_overrides=QUIET)
def run(cfg: MPPIBenchConfig) -> int:
    import torch

    from tactic_data.bench import emit
    from tactic_data.benchmark import percentiles, time_calls
    from tactic_data.robot import N_TAXELS
    from tactic_deploy.mppi import GoalPose
    from tactic_deploy.safety import SafetyProjector

    planner = _planner(cfg)
    rng = np.random.default_rng(cfg.seed)
    q = np.array([0.0, 0.4, 0.0, 1.8, 0.0, 0.9, 1.57])
    goal = GoalPose(planner._t([0.5, 0.1, 0.3]), planner._t(np.diag([1.0, -1.0, -1.0])))
    free = np.zeros(N_TAXELS)
    pressed = free.copy()
    pressed[rng.choice(N_TAXELS, cfg.contacts, replace=False)] = rng.uniform(22.0, 35.0, cfg.contacts)
    t_free = time_calls(lambda: planner.plan(q, free, goal), cfg.repeats)
    phase_log: list[dict[str, float]] = []
    t_contact = time_calls(lambda: phase_log.append(planner.plan(q, pressed, goal).timings_ms), cfg.repeats)
    phases = {k: float(np.median([p[k] for p in phase_log])) for k in phase_log[-1]}  # median per phase

    dtype = getattr(torch, cfg.dtype)
    A = torch.tensor(rng.normal(scale=0.3, size=(cfg.projection_constraints, 7)), dtype=dtype)
    b = torch.full((cfg.projection_constraints,), -0.02, dtype=dtype)
    u = torch.tensor(rng.normal(size=(cfg.projection_actions, 7)), dtype=dtype)
    with torch.inference_mode():
        t_proj = time_calls(lambda: SafetyProjector(A, b).project(u), cfg.repeats)
        projector = SafetyProjector(A, b)
        t_proj_only = time_calls(lambda: projector.project(u), cfg.repeats)
    emit({
        "bench": "mppi", "n_particles": cfg.n_particles, "horizon": cfg.horizon, "dtype": cfg.dtype,
        "torch_threads": torch.get_num_threads(), "cpu_count": os.cpu_count(),
        "what": "plan(): observe + contact-aware sampling + QP projection + kinematic rollout + "
                "joint-limit/self-collision/ee-pose/effort/active-force costs + update + select",
        **percentiles(t_free, "plan_free"),
        **percentiles(t_contact, f"plan_{cfg.contacts}contacts"),
        "plan_contacts_phases_p50_ms": {k: round(v, 3) for k, v in phases.items()},
        "projection_actions": cfg.projection_actions, "projection_constraints": cfg.projection_constraints,
        **percentiles(t_proj, "projection_with_setup"),
        **percentiles(t_proj_only, "projection"),
    })
    return 0


main = run
