"""The seed's Table III ablation in simulation: contact-aware sampling without vs. with the QP projection.

`tactic deploy-ablation seeds=10`: on the ``contact_injection`` task (regulate a fixed tool pose while
plates press on the arm at random pads, depths and times; :mod:`tactic_deploy.injection`) run the
kinematic controller twice per seed, once with ``mppi.safety.enabled=false`` and once with it on, and
report violations (control steps with any pad above F_safe) as mean ± std over the seeds.
"""

from __future__ import annotations

import copy
import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from omegaconf import MISSING

from tactic_data.stage import hydra_stage
from tactic_deploy.config import ControllerConfig, MPPIConfig
from tactic_deploy.injection import ContactInjectionTaskConfig

log = logging.getLogger(__name__)


@dataclass
class AblationConfig:
    mppi: MPPIConfig = MISSING  # planner group option (conf/mppi)
    controller: ControllerConfig = MISSING  # controller group option (conf/controller)
    task: ContactInjectionTaskConfig = field(default_factory=ContactInjectionTaskConfig)  # the injection scenario
    seeds: int = 10  # episodes per arm of the ablation (seed i = first_seed + i)
    first_seed: int = 0  # first episode seed
    out: str = "ablation_qp.json"  # JSON with per-seed and aggregate figures ("" for none)
    rrd: str = ""  # rerun recording of every episode ("" for none)


ARMS = {"contact_aware": False, "contact_aware_qp": True}  # arm name -> mppi.safety.enabled


def run_ablation(cfg: AblationConfig, progress: bool = True) -> dict:
    from tqdm import tqdm

    from tactic_data.sim import TacticEnv
    from tactic_deploy.controller import CONTROLLERS
    from tactic_deploy.runtime import Recorder, SimLoop

    if cfg.seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {cfg.seeds}")
    env = TacticEnv(cfg.task)
    rec = None
    if cfg.rrd:
        from tactic_data.viz import open_recording

        rec = open_recording(cfg.rrd, "tactic_ablation")
    results: dict[str, list[dict]] = {}
    for arm, enabled in ARMS.items():
        mppi = copy.deepcopy(cfg.mppi)
        mppi.safety.enabled = enabled
        controller = CONTROLLERS.build(cfg.controller.name, mppi, cfg.controller)
        loop = SimLoop(env, controller, "lockstep", recorder=Recorder(rec), f_safe=cfg.task.f_safe)
        runs = []
        for i in tqdm(range(cfg.seeds), desc=f"ablation {arm}", disable=not progress):
            ep = loop.run(cfg.first_seed + i, episode=i, on_step=lambda env, k: env.task.update(env.world))
            runs.append(ep.summary())
        results[arm] = runs
    if rec is not None:
        rec.flush()
    table = {}
    for arm, runs in results.items():
        v = np.array([r["violations"] for r in runs], dtype=float)
        f = np.array([r["max_force_n"] for r in runs], dtype=float)
        e = np.array([r["final_position_error_m"] or 0.0 for r in runs], dtype=float)
        table[arm] = {"violations_mean": float(v.mean()), "violations_std": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                      "violations": v.astype(int).tolist(), "max_force_mean_n": float(f.mean()),
                      "final_position_error_mean_m": float(e.mean())}
    summary = {"seeds": cfg.seeds, "control_steps_per_episode": results["contact_aware"][0]["control_steps"],
               "table": table, "task": asdict(cfg.task), "per_episode": results}
    if cfg.out:
        Path(cfg.out).parent.mkdir(parents=True, exist_ok=True)
        Path(cfg.out).write_text(json.dumps(summary, indent=2))
    return summary


@hydra_stage("deploy-ablation", AblationConfig, config_name="ablation_qp")
def run(cfg: AblationConfig) -> int:
    s = run_ablation(cfg)
    for arm, row in s["table"].items():
        print(f"{arm:>18}: violations {row['violations_mean']:.1f} ± {row['violations_std']:.1f}  "
              f"(max force {row['max_force_mean_n']:.1f} N mean)")
    print(json.dumps({"seeds": s["seeds"], **{arm: {k: row[k] for k in ("violations_mean", "violations_std")}
                                              for arm, row in s["table"].items()}}))
    return 0


main = run
