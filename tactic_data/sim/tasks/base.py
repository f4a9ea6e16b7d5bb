"""What a task is to the environment: a scene, a seeded reset, progress ξ, a success test, policies.

Tasks register themselves by name in :data:`TASKS` (``@register_task``); the environment never branches on
the task's name.
"""

from __future__ import annotations

from typing import Callable, ClassVar

import numpy as np

from tactic_data.sim.config import TaskConfig
from tactic_data.sim.world import SceneParts, World

Policy = Callable[[dict], np.ndarray]

TASKS: dict[str, type["Task"]] = {}


def register_task(cls: type["Task"]) -> type["Task"]:
    TASKS[cls.name] = cls
    return cls


class Task:
    """Base class. Subclasses set ``name``, ``config_class``, ``progress_names`` and implement the hooks."""

    name: ClassVar[str]
    config_class: ClassVar[type[TaskConfig]]
    progress_names: ClassVar[tuple[str, ...]]
    #: The success condition must hold this long (s); 0 = success on the first step it holds.
    hold_seconds: float = 0.0

    def __init__(self, cfg: TaskConfig):
        if not isinstance(cfg, self.config_class):
            raise TypeError(f"task {self.name!r} needs a {self.config_class.__name__}, got {type(cfg).__name__}")
        self.cfg = cfg

    # ---- built once
    def scene(self) -> SceneParts:
        raise NotImplementedError

    def bind(self, world: World) -> None:
        """Look up model ids after compilation."""

    # ---- per episode
    def reset(self, world: World, rng: np.random.Generator) -> None:
        """Randomise placements and start state from ``rng``; must set every field it ever changes."""
        raise NotImplementedError

    def progress(self, world: World) -> np.ndarray:
        """Ground-truth progress ξ (float64, ``len(progress_names)``)."""
        raise NotImplementedError

    def condition(self, world: World) -> bool:
        """The instantaneous success condition (held for ``hold_seconds`` to succeed)."""
        raise NotImplementedError

    def info(self, world: World) -> dict:
        """Task-specific numbers for ``info`` (goal, errors)."""
        return {}

    # ---- policies (the simulated operator); deterministic given the env's episode seed
    def expert(self, env) -> Policy:
        raise NotImplementedError

    def random_play(self, env) -> Policy:
        raise NotImplementedError
