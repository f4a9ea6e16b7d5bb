"""Run the contact-aware MPPI controller (simulation or the real arm): `tactic deploy controller=kinematic task=maze`."""

from __future__ import annotations

import json
import logging
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import MISSING

import tactic_data.sim.config  # noqa: F401  (registers the task group's schemas with Hydra)
from tactic_data.stage import hydra_stage
from tactic_deploy.config import ControllerConfig, MPPIConfig

log = logging.getLogger(__name__)


@dataclass
class DeployConfig:
    mppi: MPPIConfig = MISSING  # planner group option (conf/mppi)
    controller: ControllerConfig = MISSING  # controller group option (conf/controller)
    task: Any = MISSING  # simulator task group option (conf/task): maze, side_rollover, limb_repositioning
    backend: str = "sim"  # arm backend; only the simulator exists so far
    mode: str = "lockstep"  # lockstep (reproducible) or realtime (the simulator runs while the planner thinks)
    deadline_ms: float = 50.0  # realtime: a plan later than this is dropped and the arm holds
    episodes: int = 1  # episodes to run (episode i uses seed + i)
    seed: int = 0  # first episode seed
    orientation: bool = True  # track the goal orientation as well as the position
    rrd: str = "deploy_${task.name}.rrd"  # rerun recording ("" for none)
    rrd_paths: int = 16  # sampled tool paths drawn per replan
    summary: str = "deploy_${task.name}.json"  # JSON summary ("" for none)
    min_success_rate: float = 0.0  # exit with status 1 when the success rate is below this (a demo / CI check)


def make_env(cfg: DeployConfig):
    from tactic_data.sim import TacticEnv, task_config

    return TacticEnv(task_config(cfg.task))


def run_episodes(cfg: DeployConfig, env=None, goal_fn=None, on_step=None, progress: bool = True) -> dict:
    """Run ``cfg.episodes`` closed-loop episodes; returns the summary dict (also written to cfg.summary)."""
    from tqdm import tqdm

    from tactic_data.viz import open_recording
    from tactic_deploy.controller import CONTROLLERS
    from tactic_deploy.runtime import Recorder, SimLoop

    if cfg.backend != "sim":
        raise ValueError(f"deploy.backend {cfg.backend!r} is not available (only 'sim' is built)")
    env = env or make_env(cfg)
    controller = CONTROLLERS.build(cfg.controller.name, cfg.mppi, cfg.controller)
    rec = open_recording(cfg.rrd, "tactic_deploy") if cfg.rrd else None
    loop = SimLoop(env, controller, cfg.mode, cfg.deadline_ms, cfg.orientation, Recorder(rec, cfg.rrd_paths),
                   f_safe=env.task_cfg.f_safe)
    episodes = []
    try:
        for i in tqdm(range(cfg.episodes), desc=f"deploy {cfg.controller.name} on {env.task.name}", disable=not progress):
            ep = loop.run(cfg.seed + i, episode=i, goal_fn=goal_fn, on_step=on_step)
            episodes.append(ep.summary())
            log.info("episode %d: %s", i, episodes[-1])
    finally:
        if rec is not None:
            rec.flush()
    lat = np.concatenate([[0.0]] + [[e["planning_latency_ms"]["p50"]] for e in episodes])
    summary = {
        "controller": cfg.controller.name, "task": env.task.name, "mode": cfg.mode, "episodes": len(episodes),
        "success_rate": float(np.mean([e["success"] for e in episodes])) if episodes else 0.0,
        "violations": int(sum(e["violations"] for e in episodes)),
        "max_force_n": max((e["max_force_n"] for e in episodes), default=0.0),
        "planning_latency_p50_ms_median": float(np.median(lat[1:])) if episodes else 0.0,
        "per_episode": episodes, "rrd": cfg.rrd,
        "config": {"mppi": asdict(cfg.mppi), "controller": asdict(cfg.controller), "task": asdict(env.task_cfg)},
    }
    if cfg.summary:
        Path(cfg.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(cfg.summary).write_text(json.dumps(summary, indent=2))
    return summary


@hydra_stage("deploy", DeployConfig, config_name="deploy")
def run(cfg: DeployConfig) -> int:
    summary = run_episodes(cfg)
    brief = {k: v for k, v in summary.items() if k not in ("per_episode", "config")}
    print(json.dumps(brief))
    if summary["success_rate"] < cfg.min_success_rate:
        msg = f"success rate {summary['success_rate']:.2f} is below min_success_rate={cfg.min_success_rate:.2f}"
        log.error(msg)
        print(f"tactic deploy: {msg}", file=sys.stderr)
        return 1
    return 0


main = run
