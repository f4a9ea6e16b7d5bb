"""Scripted operators: waypoint-following experts and random play, all ``policy(obs) -> 7 joint velocities``.

They are stateful (current waypoint, random-play target) and deterministic given the episode seed: the
expert's plan comes from the task's seeded reset and random play draws from ``env.np_random_policy``.
Use :func:`make_expert` / :func:`make_random_play` right after ``env.reset(seed=...)``.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from tactic_data.sim.ik import ToolTracker, angle_between


class WaypointFollower:
    """Track a list of tool poses in turn; advance when within ``tolerance`` (m) and 10°; hold the last.

    A waypoint may carry a dwell: ``(pose, dwell_s)`` keeps tracking it that long after reaching it.
    A callable waypoint ``f(obs) -> pose`` is re-evaluated each step (for targets that move with objects).
    """

    def __init__(self, tracker: ToolTracker, waypoints: Sequence, tolerance: float = 0.02,
                 angle_tolerance_deg: float = 10.0, rot_weight: float = 1.0, dt: float = 0.025,
                 timeout_s: float = 6.0):
        self.tracker = tracker
        self.waypoints = [w if isinstance(w, tuple) else (w, 0.0) for w in waypoints]
        self.tolerance, self.angle_tolerance = tolerance, np.radians(angle_tolerance_deg)
        self.rot_weight, self.dt, self.timeout_s = rot_weight, dt, timeout_s
        self.index = 0
        self._dwell = 0.0
        self._elapsed = 0.0

    def target(self, obs: dict) -> np.ndarray:
        pose, _ = self.waypoints[self.index]
        return pose(obs) if callable(pose) else pose

    def __call__(self, obs: dict) -> np.ndarray:
        q = np.asarray(obs["q"], dtype=float)
        target = self.target(obs)
        if self.index < len(self.waypoints) - 1:
            T = self.tracker.tool_pose(q)
            close = (np.linalg.norm(T[:3, 3] - target[:3, 3]) < self.tolerance
                     and angle_between(T[:3, :3], target[:3, :3]) < self.angle_tolerance)
            self._elapsed += self.dt
            if close:
                self._dwell += self.dt
            if (close and self._dwell >= self.waypoints[self.index][1]) or self._elapsed > self.timeout_s:
                self.index += 1
                self._dwell = self._elapsed = 0.0
                target = self.target(obs)
        return self.tracker(q, target, self.rot_weight, obs.get("tactile"))


class RandomPlay:
    """Exploratory motion near task-relevant states: wander between random tool targets in a box around
    the task (some of them near the expert's own waypoints), with random orientation tilts and smoothed
    joint-velocity noise on top."""

    def __init__(self, tracker: ToolTracker, rng: np.random.Generator, lo, hi, rotation: np.ndarray,
                 nominal: Sequence[np.ndarray] = (), tilt_deg: float = 35.0, noise: float = 0.15,
                 dt: float = 0.025, target_s: tuple[float, float] = (0.8, 2.5),
                 target_fn: Callable[[dict, np.ndarray], np.ndarray] | None = None):
        self.tracker, self.rng = tracker, rng
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.rotation = np.asarray(rotation, float)
        self.nominal = [np.asarray(n, float) for n in nominal]
        self.tilt = np.radians(tilt_deg)
        self.noise, self.dt, self.target_s = noise, dt, target_s
        self.target_fn = target_fn
        self._target = None
        self._left = 0.0
        self._ou = np.zeros(7)

    def _new_target(self) -> np.ndarray:
        if self.nominal and self.rng.random() < 0.3:
            base = self.nominal[self.rng.integers(len(self.nominal))]
            p = base[:3, 3] + self.rng.normal(0.0, 0.05, 3)
        else:
            p = self.rng.uniform(self.lo, self.hi)
        tilt = Rotation.from_rotvec(self.rng.normal(0.0, self.tilt / 2, 3)).as_matrix()
        T = np.eye(4)
        T[:3, :3] = tilt @ self.rotation
        T[:3, 3] = p
        return T

    def __call__(self, obs: dict) -> np.ndarray:
        if self._target is None or self._left <= 0.0:
            self._target = self._new_target()
            self._left = self.rng.uniform(*self.target_s)
        self._left -= self.dt
        target = self.target_fn(obs, self._target) if self.target_fn else self._target
        dq = self.tracker(np.asarray(obs["q"], float), target, forces=obs.get("tactile"))
        # Ornstein-Uhlenbeck noise (time constant ~0.25 s) so the motion is smooth but not scripted.
        self._ou += -self._ou * (self.dt / 0.25) + self.noise * np.sqrt(2 * self.dt / 0.25) * self.rng.normal(size=7)
        return dq + self._ou


def make_expert(env) -> Callable[[dict], np.ndarray]:
    """The scripted expert for the env's current episode (call after ``env.reset(seed=...)``)."""
    env = getattr(env, "unwrapped", env)
    if env.episode_seed is None:
        raise RuntimeError("reset the environment (env.reset(seed=...)) before making its expert")
    return env.task.expert(env)


def make_random_play(env) -> Callable[[dict], np.ndarray]:
    """Random play for the env's current episode (call after ``env.reset(seed=...)``)."""
    env = getattr(env, "unwrapped", env)
    if env.episode_seed is None:
        raise RuntimeError("reset the environment (env.reset(seed=...)) before making its random play")
    return env.task.random_play(env)


def run_episode(env, policy: Callable[[dict], np.ndarray], obs: dict, on_step=None) -> dict:
    """Run ``policy`` until success or the time limit; returns a summary."""
    env = getattr(env, "unwrapped", env)
    terminated = truncated = False
    info: dict = {}
    max_force = float(np.max(obs["tactile"]))
    while not (terminated or truncated):
        action = policy(obs)
        obs, _, terminated, truncated, info = env.step(action)
        max_force = max(max_force, float(np.max(obs["tactile"])))
        if on_step is not None:
            on_step(obs, action, info)
    return {"success": bool(obs["success"]), "steps": env.control_steps, "seconds": env.control_steps * env.dt,
            "violations": env.violations, "clipped_commands": env.clipped_commands,
            "max_force": max_force, "progress": obs["progress"].tolist(), "seed": env.episode_seed}


POLICY_MAKERS = {"expert": make_expert, "random": make_random_play}


def evaluate(env, policy: str = "expert", seeds: Sequence[int] = range(10)) -> dict:
    """Run one episode per seed with the task's scripted ``expert`` or ``random`` play (no rendering) and
    count successes: ``{"task", "policy", "episodes", "successes", "success_rate", "seeds_failed",
    "episodes_detail"}``."""
    if policy not in POLICY_MAKERS:
        raise ValueError(f"policy must be one of {sorted(POLICY_MAKERS)}, got {policy!r}")
    env = getattr(env, "unwrapped", env)
    details = []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        details.append(run_episode(env, POLICY_MAKERS[policy](env), obs))
    wins = sum(d["success"] for d in details)
    return {"task": env.task.name, "policy": policy, "episodes": len(details), "successes": wins,
            "success_rate": wins / max(len(details), 1),
            "seeds_failed": [d["seed"] for d in details if not d["success"]], "episodes_detail": details}
