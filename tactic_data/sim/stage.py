"""Run expert (or random-play) episodes of a simulated task and draw them in rerun (`tactic sim`)."""

from __future__ import annotations

import json
import logging

import numpy as np

from tactic_data.sim.config import SimStageConfig
from tactic_data.stage import hydra_stage

log = logging.getLogger(__name__)

POLICIES = ("expert", "random")


def _log_step(rec, env, obs, action, kin, frame=None) -> None:
    import rerun as rr

    from tactic_data.robot import TAXEL_NAMES
    from tactic_data.viz import log_arm

    rec.set_time("sim_time", duration=env.sim_time_ns * 1e-9)
    forces = obs["tactile"]
    log_arm(rec, kin.compute(obs["q"], jacobians=False), forces)
    for name, f in zip(TAXEL_NAMES, forces):
        rec.log(f"skin/{name}", rr.Scalars(float(f)))
    for j, (qj, aj) in enumerate(zip(obs["q"], action)):
        rec.log(f"joints/q/{j + 1}", rr.Scalars(float(qj)))
        rec.log(f"joints/command/{j + 1}", rr.Scalars(float(aj)))
    for name, value in zip(env.task.progress_names, obs["progress"]):
        rec.log(f"progress/{name}", rr.Scalars(float(value)))
    if frame is not None:
        rec.log("camera/rgb", rr.Image(frame.rgb))
        rec.log("camera/depth", rr.DepthImage(frame.depth, meter=1000.0))
        if frame.segmentation is not None:
            rec.log("camera/segmentation", rr.SegmentationImage(frame.segmentation))


@hydra_stage("sim", SimStageConfig, config_name="sim")
def run(cfg: SimStageConfig) -> list[dict]:
    from tqdm import tqdm

    from tactic_data.robot import Kinematics
    from tactic_data.sim import SEGMENTATION_CLASSES, TacticEnv, make_expert, make_random_play
    from tactic_data.viz import open_recording

    if cfg.policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {cfg.policy!r}")
    if cfg.episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {cfg.episodes}")
    env = TacticEnv(cfg.task, camera=cfg.camera, controller=cfg.controller)
    kin = Kinematics(limits="ignore")
    rec = None
    if cfg.rrd:
        import rerun as rr

        rec = open_recording(cfg.rrd, f"tactic_sim_{env.task.name}")
        rec.log("camera", rr.Pinhole(image_from_camera=env.K, resolution=[cfg.camera.width, cfg.camera.height],
                                     camera_xyz=rr.ViewCoordinates.RDF), static=True)
        T = env.T_base_camera
        rec.log("camera", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
        rec.log("camera/segmentation", rr.AnnotationContext(
            [(v, k) for k, v in SEGMENTATION_CLASSES.items()]), static=True)
    summaries = []
    try:
        for ep in range(cfg.episodes):
            obs, _ = env.reset(seed=cfg.seed + ep)
            policy = make_expert(env) if cfg.policy == "expert" else make_random_play(env)
            steps = int(round(env.task_cfg.episode_seconds / env.dt))
            bar = tqdm(total=steps, desc=f"{env.task.name} {cfg.policy} seed {cfg.seed + ep}", leave=False)
            done = False
            max_force = 0.0
            while not done:
                action = policy(obs)
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
                max_force = max(max_force, float(obs["tactile"].max()))
                if rec is not None:
                    frame = env.render_camera() if env.control_steps % cfg.render_every == 0 or done else None
                    _log_step(rec, env, obs, info["applied_action"], kin, frame)
                bar.update(1)
            bar.close()
            summary = {"task": env.task.name, "policy": cfg.policy, "seed": cfg.seed + ep,
                       "success": bool(obs["success"]), "seconds": round(env.control_steps * env.dt, 3),
                       "violations": env.violations, "clipped_commands": env.clipped_commands,
                       "max_pad_force_n": round(max_force, 2),
                       "progress": [round(float(v), 4) for v in obs["progress"]]}
            print(json.dumps(summary), flush=True)
            summaries.append(summary)
        wins = sum(s["success"] for s in summaries)
        print(json.dumps({"task": env.task.name, "policy": cfg.policy, "episodes": len(summaries),
                          "successes": wins, "seeds": [cfg.seed, cfg.seed + cfg.episodes - 1],
                          "seeds_failed": [s["seed"] for s in summaries if not s["success"]]}), flush=True)
        log.info("%s %s: %d of %d episodes succeeded", env.task.name, cfg.policy, wins, len(summaries))
    finally:
        env.close()
        if rec is not None:
            rec.flush()
            print(f"rerun recording written to {cfg.rrd}")
    return summaries


main = run
