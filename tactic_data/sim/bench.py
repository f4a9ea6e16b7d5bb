"""Benchmark: physics real-time factor without rendering, and camera render time per frame."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import MISSING

from tactic_data.stage import QUIET, hydra_stage


@dataclass
class SimBenchConfig:
    defaults: list[Any] = field(default_factory=lambda: [{"task": "maze"}, "_self_"])
    task: Any = MISSING  # task group option whose scene is simulated: maze, side_rollover, limb_repositioning
    physics_seconds: float = 10.0  # simulated seconds for the real-time factor (expert driving the arm)
    frames: int = 60  # timed frames per resolution
    seed: int = 0
    physics_cores: int = 1  # CPUs the physics measurement is pinned to (0 = leave the affinity alone)


def _physics_rtf(env, seconds: float, policy_fn) -> tuple[float, float]:
    """(RTF with the scripted expert computing actions, RTF of physics + controller alone)."""
    obs, _ = env.reset(seed=0)
    policy = policy_fn(env)
    steps = int(round(seconds / env.dt))
    actions = []
    t0 = time.perf_counter()
    for _ in range(steps):
        a = policy(obs)
        actions.append(a)
        obs, *_ = env.step(a)
    with_policy = seconds / (time.perf_counter() - t0)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:  # replay: physics + controller + observation only
        env.step(a)
    physics = seconds / (time.perf_counter() - t0)
    return with_policy, physics


@hydra_stage("sim", SimBenchConfig, hydra_overrides=QUIET)
def run(cfg: SimBenchConfig) -> int:
    from tactic_data.bench import emit
    from tactic_data.benchmark import percentiles, time_calls
    from tactic_data.sim import CameraConfig, TacticEnv, make_expert

    env = TacticEnv(cfg.task)
    allowed = os.sched_getaffinity(0)
    pinned = sorted(allowed)[:cfg.physics_cores] if cfg.physics_cores > 0 else sorted(allowed)
    try:
        os.sched_setaffinity(0, pinned)  # physics is single-threaded: measure it on one core
        rtf_policy, rtf = _physics_rtf(env, cfg.physics_seconds, make_expert)
    finally:
        os.sched_setaffinity(0, allowed)
    env.close()
    figures = {"bench": "sim", "task": env.task.name, "cpu_count": os.cpu_count(), "physics_cores": len(pinned),
               "physics_hz": 1000, "control_hz": 40,
               "physics_rtf": round(rtf, 2), "rtf_with_expert": round(rtf_policy, 2)}
    for w, h in ((320, 240), (640, 480)):
        env = TacticEnv(cfg.task, camera=CameraConfig(name=f"d455_{w}x{h}", width=w, height=h))
        env.reset(seed=cfg.seed)
        for seg, key in ((True, "rgbd_seg"), (False, "rgbd")):
            ms = time_calls(lambda: env.render_camera(segmentation=seg), cfg.frames, warmup=3)
            figures.update({k.replace("render", f"render_{w}x{h}_{key}"): v
                            for k, v in percentiles(np.asarray(ms), "render").items()})
        env.close()
    emit(figures)
    return 0


main = run
