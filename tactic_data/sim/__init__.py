"""MuJoCo simulation of the Gen3 with its skin and camera, and the seed's three tasks (see docs/sim.md).

Importing this package registers the gymnasium environments ``tactic/Maze-v0``,
``tactic/SideRollover-v0`` and ``tactic/LimbRepositioning-v0`` (keyword arguments of ``gym.make`` go
to :class:`TacticEnv`: ``camera=``, ``controller=``, ``render_during_step=``, and ``task=`` overrides as a
dict or a task config).
"""

import os

# Headless rendering: must be chosen before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as _gym  # noqa: E402

from tactic_data.sim.camera import CameraFrame, SimCamera  # noqa: E402
from tactic_data.sim.config import (  # noqa: E402
    CameraConfig, ControllerConfig, LimbRepositioningTaskConfig, MazeTaskConfig, SideRolloverTaskConfig,
    TaskConfig,
)
from tactic_data.sim.env import TacticEnv, task_config  # noqa: E402
from tactic_data.sim.policies import evaluate, make_expert, make_random_play, run_episode  # noqa: E402
from tactic_data.sim.world import SEGMENTATION_CLASSES  # noqa: E402

#: gymnasium id -> task name
ENV_IDS = {
    "tactic/Maze-v0": "maze",
    "tactic/SideRollover-v0": "side_rollover",
    "tactic/LimbRepositioning-v0": "limb_repositioning",
}


def _make(task_name: str, task=None, **kwargs) -> TacticEnv:
    if task is None:
        cfg = task_config(task_name)
    elif isinstance(task, dict):
        cfg = task_config({"name": task_name, **task})
    else:
        cfg = task_config(task)
        if cfg.name != task_name:
            raise ValueError(f"this environment runs {task_name!r}, got a config for {cfg.name!r}")
    return TacticEnv(cfg, **kwargs)


for _env_id, _task in ENV_IDS.items():
    if _env_id not in _gym.registry:
        _gym.register(_env_id, entry_point="tactic_data.sim:_make", kwargs={"task_name": _task},
                      disable_env_checker=True)

__all__ = [
    "CameraConfig", "CameraFrame", "ControllerConfig", "ENV_IDS", "LimbRepositioningTaskConfig",
    "MazeTaskConfig", "SEGMENTATION_CLASSES", "SideRolloverTaskConfig", "SimCamera", "TacticEnv",
    "TaskConfig", "evaluate", "make_expert", "make_random_play", "run_episode", "task_config",
]
