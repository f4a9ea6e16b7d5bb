"""Controllers: what turns an observation into joint-velocity commands (a registry; `controller=` picks one).

``kinematic`` is MPPI with kinematic rollouts and costs. A learned controller (world model) registers
its own name: it encodes the observation into latents (``extras``) that its rollout model and cost terms
read, and reuses the same planner.
"""

from __future__ import annotations

import numpy as np

from tactic_deploy.config import ControllerConfig, MPPIConfig
from tactic_deploy.mppi import MPPI, GoalPose, PlanResult
from tactic_deploy.registry import Registry

CONTROLLERS: Registry["Controller"] = Registry("controller")


class Controller:
    """Observation dict (``q``, ``tactile``, ...) + goal -> :class:`PlanResult` (the next m actions)."""

    def __init__(self, mppi: MPPIConfig, controller: ControllerConfig):
        self.planner = MPPI(mppi, controller)

    def reset(self, episode_seed: int | None = None) -> None:
        self.planner.reset(episode_seed)

    def extras(self, obs: dict) -> dict:
        """Observation-side inputs of learned models (latents); the kinematic controller has none."""
        return {}

    def goal(self, pose: np.ndarray | None, orientation: bool = True) -> GoalPose | None:
        if pose is None:
            return None
        t = self.planner._t
        return GoalPose(t(pose[:3, 3]), t(pose[:3, :3]) if orientation else None)

    def act(self, obs: dict, goal: GoalPose | None) -> PlanResult:
        return self.planner.plan(obs.get("q"), obs.get("tactile"), goal, self.extras(obs))


CONTROLLERS.register("kinematic")(Controller)
