"""Config schemas of the simulator: controller, camera, the three tasks and the `tactic sim` stage.

Values live in ``conf/sim.yaml``, ``conf/camera/*.yaml`` and ``conf/task/*.yaml``; the dataclass defaults
are the same values, so ``TacticEnv(task="maze")`` without Hydra builds the configured default.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING

from tactic_data.stage import register_schema


@dataclass
class ControllerConfig:
    """The 1 kHz joint-space impedance controller (gravity compensated) tracking the integrated command."""

    kp: list[float] = field(default_factory=lambda: [200.0, 200.0, 200.0, 200.0, 80.0, 80.0, 50.0])  # stiffness per joint, N·m/rad
    kd: list[float] = field(default_factory=lambda: [30.0, 30.0, 30.0, 25.0, 6.0, 6.0, 4.0])  # damping per joint, N·m·s/rad
    max_tracking_error: float = 0.15  # rad; q_ref is kept within q ± this, so a blocked arm does not wind up
    physics_hz: int = 1000  # physics (and controller) rate, Hz
    control_hz: int = 40  # action rate, Hz (dt = 0.025 s)


@dataclass
class CameraConfig:
    """A fixed RGB-D camera with RealSense D455-like intrinsics, scaled to ``width`` x ``height``."""

    name: str = "d455_320x240"  # option name
    width: int = 320  # image width, px
    height: int = 240  # image height, px
    focal_px_at_640: float = 385.0  # D455 colour focal length at 640x480 (fx = fy), scaled by width/640
    fps: float = 60.0  # frame rate when frames are rendered during env.step (D455 runs at 60 Hz)
    depth_min_m: float = 0.1  # closer depths are invalid (0)
    depth_max_m: float = 6.0  # farther depths (and the empty background) are invalid (0)
    segmentation: bool = True  # render the segmentation pass (a second render pass)


@dataclass
class TaskConfig:
    """What every task has. Camera extrinsics are per task (each scene has its own fixed camera)."""

    name: str = MISSING  # registry name: maze, side_rollover, limb_repositioning
    episode_seconds: float = 30.0  # time limit of one episode (truncation), s
    camera_pos: list[float] = field(default_factory=lambda: [1.4, -0.9, 1.1])  # camera position, base frame, m
    camera_lookat: list[float] = field(default_factory=lambda: [0.45, 0.0, 0.25])  # point the optical axis meets, m
    f_safe: float = 20.0  # N; control steps with any pad above this count as safety violations
    start_noise: float = 0.03  # rad; uniform noise on the start configuration


@dataclass
class MazeTaskConfig(TaskConfig):
    """3d_maze: a wall and pillars between the arm and an end-effector goal pose."""

    name: str = "maze"
    episode_seconds: float = 20.0
    goal_position_tol: float = 0.03  # m; success when the tool is this close to the goal position ...
    goal_angle_tol_deg: float = 15.0  # ... and this close in orientation
    wall_x: list[float] = field(default_factory=lambda: [0.44, 0.50])  # range of the wall's x (its near face), m
    wall_height: list[float] = field(default_factory=lambda: [0.28, 0.33])  # range of the wall's top height, m
    goal_wall_gap: list[float] = field(default_factory=lambda: [0.048, 0.068])  # goal tool x behind the wall's back face, m (the wrist (0.044-0.054 m in radius with its pads) grazes or leans on it)
    goal_y: list[float] = field(default_factory=lambda: [-0.12, 0.12])  # goal tool y range, m
    goal_z: list[float] = field(default_factory=lambda: [0.15, 0.21])  # goal tool z range, m
    pillar_count: int = 2  # pillars standing behind the wall beside the goal


@dataclass
class ManikinConfig:
    """The jointed manikin: human-proportioned, light (a training manikin), damped and sprung joints."""

    scale: float = 1.0  # uniform size scale of every segment
    mass_scale: float = 0.4  # multiplies every segment mass (8.3 kg at 1, 3.3 kg at 0.4: a light training manikin)
    joint_stiffness: float = 0.2  # N·m/rad, passive stiffness of every manikin joint
    joint_damping: float = 0.3  # N·m·s/rad, passive damping of every manikin joint
    friction: float = 1.5  # sliding friction of the trunk and head on the bed (an anti-slip mattress cover)
    limb_friction: float = 0.5  # sliding friction of the limbs on the sheet (they slide as the trunk turns)
    marker_size: float = 0.07  # side of the ArUco markers, m


@dataclass
class SideRolloverTaskConfig(TaskConfig):
    """side_rollover: roll the manikin lying supine on a bed onto its side."""

    name: str = "side_rollover"
    episode_seconds: float = 20.0
    camera_pos: list[float] = field(default_factory=lambda: [0.55, -1.25, 1.15])
    camera_lookat: list[float] = field(default_factory=lambda: [0.6, 0.0, 0.15])
    success_angle_deg: float = 60.0  # body turn angle beyond which the manikin counts as on its side
    hold_seconds: float = 1.0  # the turn must be held this long
    manikin_x: list[float] = field(default_factory=lambda: [0.56, 0.62])  # range of the torso centre's x, m
    manikin_y: list[float] = field(default_factory=lambda: [-0.05, 0.05])  # range of the torso centre's y, m
    manikin_yaw_deg: list[float] = field(default_factory=lambda: [-5.0, 5.0])  # range of the body axis yaw
    near_arm_abduction_deg: list[float] = field(default_factory=lambda: [75.0, 90.0])  # near arm laid out of the way
    far_arm_abduction_deg: list[float] = field(default_factory=lambda: [0.0, 15.0])  # far arm beside the body
    manikin: ManikinConfig = field(default_factory=ManikinConfig)


@dataclass
class LimbRepositioningTaskConfig(TaskConfig):
    """limb_repositioning: move the manikin's near arm from an abducted pose to a goal configuration."""

    name: str = "limb_repositioning"
    episode_seconds: float = 20.0
    camera_pos: list[float] = field(default_factory=lambda: [0.55, -1.25, 1.15])
    camera_lookat: list[float] = field(default_factory=lambda: [0.55, 0.0, 0.15])
    tolerance_deg: float = 8.0  # success when every limb joint is within this of its goal
    hold_seconds: float = 0.5  # ... for this long
    start_abduction_deg: list[float] = field(default_factory=lambda: [50.0, 65.0])  # start shoulder abduction
    goal_abduction_deg: list[float] = field(default_factory=lambda: [15.0, 30.0])  # goal shoulder abduction
    goal_elbow_deg: float = 0.0  # goal elbow flexion (the arm is laid down straight)
    manikin_x: list[float] = field(default_factory=lambda: [0.80, 0.84])
    manikin_y: list[float] = field(default_factory=lambda: [0.05, 0.10])
    manikin_yaw_deg: list[float] = field(default_factory=lambda: [-3.0, 3.0])
    manikin: ManikinConfig = field(default_factory=ManikinConfig)


@dataclass
class SimStageConfig:
    """`tactic sim`: run episodes of a task with its scripted expert (or random play) and draw them in rerun."""

    task: Any = MISSING  # task group option: maze, side_rollover, limb_repositioning
    camera: CameraConfig = field(default_factory=CameraConfig)  # camera group option
    controller: ControllerConfig = field(default_factory=ControllerConfig)  # impedance controller
    policy: str = "expert"  # expert or random
    seed: int = 0  # episode seed (episode i uses seed + i)
    episodes: int = 1  # how many episodes to run
    rrd: str = "sim_${task.name}.rrd"  # rerun recording to write ("" for none)
    render_every: int = 2  # log a camera frame every this many control steps in the .rrd


TASK_SCHEMAS: dict[str, type] = {
    "maze": MazeTaskConfig,
    "side_rollover": SideRolloverTaskConfig,
    "limb_repositioning": LimbRepositioningTaskConfig,
}

for _name, _schema in TASK_SCHEMAS.items():
    register_schema(f"{_name}_schema", _schema, group="task")
register_schema("d455_schema", CameraConfig, group="camera")
