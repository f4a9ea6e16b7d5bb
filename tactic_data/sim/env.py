"""The task environment (gymnasium): 7 joint velocities at 40 Hz in, joint state + skin + progress out.

Timing. ``step(action)`` holds the (clipped) command for one control period (25 physics steps of 1 ms at
the defaults). Everything is stamped with :attr:`TacticEnv.sim_time_ns` (integer ns since reset). For a
recorder that samples the camera at 60 Hz and acts at 40 Hz there are two ways:

* ``TacticEnv(..., render_during_step=True)``: each ``step`` renders the camera at every camera instant
  (k / fps) it passes and returns those frames in ``info["camera_frames"]`` (each with its timestamp);
* drive time yourself: :meth:`set_command` (validate + clip + hold), :meth:`advance` (N physics steps),
  :meth:`render_camera` and :meth:`observe` at any sim time, then :meth:`end_control_step` once per
  control period to update success / safety bookkeeping (``step`` is exactly these calls).
"""

from __future__ import annotations

from dataclasses import asdict

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tactic_data.robot import N_TAXELS, gen3
from tactic_data.sim.camera import CameraFrame, SimCamera
from tactic_data.sim.config import TASK_SCHEMAS, CameraConfig, ControllerConfig, TaskConfig
from tactic_data.sim.tasks import TASKS
from tactic_data.sim.world import World

N = gen3.N_JOINTS


def task_config(task: str | TaskConfig | dict, **overrides) -> TaskConfig:
    """A task config from a name (defaults), a dict (``{"name": ..., ...}``) or a config object."""
    if isinstance(task, TaskConfig):
        return task
    if isinstance(task, dict):
        task = dict(task)
        name = task.pop("name", None)
        overrides = {**task, **overrides}
    else:
        name = task
    if name not in TASK_SCHEMAS:
        raise ValueError(f"unknown task {name!r}; known: {sorted(TASK_SCHEMAS)}")
    return TASK_SCHEMAS[name](**overrides)


class TacticEnv(gym.Env):
    """One task in the MuJoCo world. See the module docstring for timing and docs/sim.md for the API."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(self, task: str | TaskConfig | dict = "maze", camera: CameraConfig | None = None,
                 controller: ControllerConfig | None = None, render_during_step: bool = False,
                 render_mode: str | None = None):
        self.task_cfg = task_config(task)
        self.task = TASKS[self.task_cfg.name](self.task_cfg)
        self.camera_cfg = camera or CameraConfig()
        self.controller_cfg = controller or ControllerConfig()
        self.world = World(self.task.scene(), self.camera_cfg, self.controller_cfg,
                           self.task_cfg.camera_pos, self.task_cfg.camera_lookat)
        self.task.bind(self.world)
        self.render_during_step = render_during_step
        self.render_mode = render_mode
        self._camera: SimCamera | None = None
        self.dt = 1.0 / self.controller_cfg.control_hz
        lim = gen3.velocity_limits().astype(np.float32)
        self.action_space = spaces.Box(-lim, lim, dtype=np.float32)
        inf = np.inf
        d_g = len(self.task.progress_names)
        self.observation_space = spaces.Dict({
            "q": spaces.Box(-inf, inf, (N,), np.float64),
            "dq": spaces.Box(-inf, inf, (N,), np.float64),
            "tau": spaces.Box(-inf, inf, (N,), np.float64),
            "tactile": spaces.Box(0.0, inf, (N_TAXELS,), np.float64),
            "progress": spaces.Box(-inf, inf, (d_g,), np.float64),
            "success": spaces.Discrete(2),
        })
        self.episode_seed: int | None = None
        self.np_random_policy = np.random.default_rng(0)
        self._reset_counters()

    # ---- properties other stages rely on
    @property
    def sim_time_ns(self) -> int:
        """Simulation time since reset in integer nanoseconds (the clock of every sample)."""
        return self.world.time_ns

    @property
    def camera(self) -> SimCamera:
        if self._camera is None:
            self._camera = SimCamera(self.world, self.task_cfg.camera_pos, self.task_cfg.camera_lookat)
        return self._camera

    @property
    def K(self) -> np.ndarray:
        """Camera intrinsics (3x3, OpenCV convention)."""
        return self.camera.K.copy()

    @property
    def T_base_camera(self) -> np.ndarray:
        """Camera extrinsics: pose of the optical frame (x right, y down, z forward) in the base frame."""
        return self.camera.T_base_camera.copy()

    def _reset_counters(self) -> None:
        self.held_steps = 0
        self.control_steps = 0
        self.violations = 0
        self.clipped_commands = 0
        self.succeeded = False
        self._next_frame = 0

    # ---- gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        self.episode_seed = int(seed)
        self.world.reset()
        self.task.reset(self.world, np.random.default_rng([self.episode_seed, 0]))
        self.np_random_policy = np.random.default_rng([self.episode_seed, 1])
        self.world.forward()
        settle = getattr(self.task, "settle_steps", 0)
        if settle:  # let passive objects come to rest, then restart the clock
            self.world.advance(settle)
            self.world.steps = 0
        self.world.forward()
        self._reset_counters()
        frames = self._due_frames() if self.render_during_step else []
        return self.observe(), self._info(frames)

    def step(self, action):
        applied, clipped = self.set_command(action)
        frames: list[CameraFrame] = []
        remaining = self.world.substeps
        while remaining > 0:
            n = remaining
            if self.render_during_step:
                n = min(n, max(1, self._steps_to_next_frame()))
            self.advance(n)
            remaining -= n
            if self.render_during_step:
                frames += self._due_frames()
        self.end_control_step()
        obs = self.observe()
        info = self._info(frames)
        info["applied_action"] = applied
        info["clipped"] = clipped
        terminated = self.succeeded
        truncated = self.control_steps * self.dt >= self.task_cfg.episode_seconds - 1e-9
        return obs, float(self.succeeded), terminated, truncated, info

    def render(self):
        return self.camera.render(segmentation=False).rgb

    def close(self):
        if self._camera is not None:
            self._camera.close()
            self._camera = None

    # ---- finer-grained API (recorder)
    def set_command(self, action) -> tuple[np.ndarray, np.ndarray]:
        """Validate and clip a joint-velocity command and hold it. NaN/inf or a wrong shape raise ValueError
        (the arm holds: the command becomes zero). Returns (applied command, mask of clipped joints)."""
        applied, clipped = self.world.set_command(action)
        self.clipped_commands += int(clipped.any())
        return applied, clipped

    def advance(self, n_steps: int) -> None:
        """Advance physics by ``n_steps`` physics steps (1 ms each) holding the current command."""
        self.world.advance(n_steps)

    def advance_ms(self, ms: float) -> None:
        """Advance physics by ``ms`` milliseconds (rounded to whole physics steps)."""
        self.advance(int(round(ms * 1e6 / self.world.timestep_ns)))

    def render_camera(self, segmentation: bool | None = None) -> CameraFrame:
        """Render the camera now: rgb (H,W,3) uint8, depth (H,W) uint16 mm (0 invalid), segmentation (H,W)
        uint8 classes (see SEGMENTATION_CLASSES) or None when skipped, stamped with sim_time_ns."""
        return self.camera.render(segmentation)

    def end_control_step(self) -> None:
        """Bookkeeping once per control period: success hold timer and safety violations."""
        self.control_steps += 1
        if self.world.pad_forces.max() > self.task_cfg.f_safe:
            self.violations += 1
        if self.task.condition(self.world):
            self.held_steps += 1
        else:
            self.held_steps = 0
        hold = getattr(self.task, "hold_seconds", 0.0)
        if self.held_steps > 0 and self.held_steps * self.dt >= hold - 1e-9:
            self.succeeded = True

    def observe(self) -> dict:
        w = self.world
        return {
            "q": w.q, "dq": w.dq, "tau": w.tau, "tactile": w.pad_forces,
            "progress": self.task.progress(w), "success": int(self.succeeded),
        }

    # ---- helpers
    def _frame_time_ns(self, k: int) -> int:
        return (k * 1_000_000_000_000) // int(round(self.camera_cfg.fps * 1000))  # k / fps, in ns

    def _steps_to_next_frame(self) -> int:
        due = self._frame_time_ns(self._next_frame)
        return -(-(due - self.world.time_ns) // self.world.timestep_ns)

    def _due_frames(self) -> list[CameraFrame]:
        frames = []
        while self._frame_time_ns(self._next_frame) <= self.world.time_ns:
            if not frames:
                frames.append(self.camera.render())
            self._next_frame += 1
        return frames

    def _info(self, frames: list[CameraFrame]) -> dict:
        info = {
            "sim_time_ns": self.sim_time_ns, "episode_seed": self.episode_seed, "task": self.task.name,
            "violations": self.violations, "clipped_commands": self.clipped_commands,
            "tool_pose": self.world.tool_pose(), "held_s": self.held_steps * self.dt,
            **self.task.info(self.world),
        }
        if self.render_during_step:
            info["camera_frames"] = frames
        return info

    def config_dict(self) -> dict:
        return {"task": asdict(self.task_cfg), "camera": asdict(self.camera_cfg),
                "controller": asdict(self.controller_cfg)}
