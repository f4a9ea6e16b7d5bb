"""3d_maze: a wall and pillars between the arm and an end-effector goal pose behind the wall.

The goal lies low and close behind the wall (the wrist, 4.4-5.4 cm in radius with its pads, ends 0-2 cm
from the wall's back face), so the arm works against the wall and pillars: whole-arm contact is part of
the task (the skin and ``f_safe`` violations measure it). The scripted expert reaches over the top and
comes down just behind the back face without leaning on it. Success: tool within
``goal_position_tol`` and ``goal_angle_tol_deg`` of the goal pose. Progress ξ = (tool-to-goal distance,
tool-to-goal angle).
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

import numpy as np

from tactic_data.robot import gen3
from tactic_data.sim.config import MazeTaskConfig
from tactic_data.sim.ik import ToolTracker, angle_between
from tactic_data.sim.tasks.base import Task, register_task
from tactic_data.sim.world import SceneParts, World, env_geom

WALL_THICKNESS = 0.05  # m
WALL_HALF_WIDTH = 0.45  # m, along y: too wide to go around
WALL_HALF_HEIGHT = 0.35  # m; the wall's z is set so its top is at the sampled height
PILLAR_RADIUS = 0.025
PILLAR_HALF_HEIGHT = 0.35
#: Start configuration seed for IK: Kinova's "home" (tool forward) bent towards the start pose.
HOME = np.deg2rad([0.0, 15.0, 180.0, -130.0, 0.0, 55.0, 90.0])
DOWN = np.diag([1.0, -1.0, -1.0])  # tool z axis pointing down


def _rz(a: float) -> np.ndarray:
    return gen3.rot_z(a)


def _pose(R: np.ndarray, p) -> np.ndarray:
    return gen3.homogeneous(R, p)


@register_task
class MazeTask(Task):
    name = "maze"
    config_class = MazeTaskConfig
    progress_names = ("goal_distance_m", "goal_angle_rad")

    def __init__(self, cfg: MazeTaskConfig):
        super().__init__(cfg)
        self.tracker = ToolTracker(posture=HOME)
        self.start_pose = _pose(DOWN, [0.30, -0.22, 0.45])
        self.q_start_nominal = self.tracker.solve(HOME, self.start_pose)
        self.goal = np.eye(4)
        self.wall_top = 0.0
        self.wall_x = 0.0

    def scene(self) -> SceneParts:
        wall = ET.Element("body", name="obstacle_wall")
        env_geom(wall, "obstacle_wall", type="box", rgba="0.7 0.45 0.3 1", friction="0.4 0.005 0.0001",
                 size=f"{WALL_THICKNESS / 2} {WALL_HALF_WIDTH} {WALL_HALF_HEIGHT}")
        bodies = [wall]
        for i in range(self.cfg.pillar_count):
            pillar = ET.Element("body", name=f"obstacle_pillar_{i}")
            env_geom(pillar, f"obstacle_pillar_{i}", type="cylinder", rgba="0.3 0.5 0.7 1",
                     size=f"{PILLAR_RADIUS} {PILLAR_HALF_HEIGHT}")
            bodies.append(pillar)
        goal = ET.Element("body", name="goal_marker", mocap="true")
        ET.SubElement(goal, "geom", name="goal_marker", type="box", size="0.01 0.01 0.03", pos="0 0 -0.03",
                      contype="0", conaffinity="0", group="5", rgba="0 1 0 0.5")
        bodies.append(goal)
        return SceneParts(bodies=bodies)

    def bind(self, world: World) -> None:
        m = world.model
        self.wall_body = m.body("obstacle_wall").id
        self.pillar_bodies = [m.body(f"obstacle_pillar_{i}").id for i in range(self.cfg.pillar_count)]
        self.goal_mocap = m.body_mocapid[m.body("goal_marker").id]

    def reset(self, world: World, rng: np.random.Generator) -> None:
        c = self.cfg
        m, d = world.model, world.data
        self.wall_x = rng.uniform(*c.wall_x)
        self.wall_top = rng.uniform(*c.wall_height)
        m.body_pos[self.wall_body] = [self.wall_x + WALL_THICKNESS / 2, 0.0, self.wall_top - WALL_HALF_HEIGHT]
        gap = rng.uniform(*c.goal_wall_gap)
        goal_p = np.array([self.wall_x + WALL_THICKNESS + gap, rng.uniform(*c.goal_y), rng.uniform(*c.goal_z)])
        yaw = rng.uniform(-0.5, 0.5)
        self.goal = _pose(_rz(yaw) @ DOWN, goal_p)
        for i, body in enumerate(self.pillar_bodies):
            side = 1.0 if i % 2 == 0 else -1.0
            py = goal_p[1] + side * rng.uniform(0.13, 0.18)
            px = goal_p[0] + rng.uniform(-0.03, 0.05)
            top = self.wall_top + rng.uniform(-0.08, 0.02)
            m.body_pos[body] = [px, py, top - PILLAR_HALF_HEIGHT]
        d.mocap_pos[self.goal_mocap] = goal_p
        q = self.q_start_nominal + rng.uniform(-c.start_noise, c.start_noise, gen3.N_JOINTS)
        world.reset_arm(q)

    def _errors(self, world: World) -> tuple[float, float]:
        T = world.tool_pose()
        return float(np.linalg.norm(T[:3, 3] - self.goal[:3, 3])), angle_between(T[:3, :3], self.goal[:3, :3])

    def progress(self, world: World) -> np.ndarray:
        return np.array(self._errors(world))

    def condition(self, world: World) -> bool:
        dist, ang = self._errors(world)
        return dist <= self.cfg.goal_position_tol and ang <= np.radians(self.cfg.goal_angle_tol_deg)

    def info(self, world: World) -> dict:
        return {"goal_pose": self.goal.copy(), "wall_x": self.wall_x, "wall_top": self.wall_top}

    # ---- policies
    def waypoints(self) -> list[np.ndarray]:
        """Up in front of the wall, across above it, then down behind it onto the goal."""
        above = self.wall_top + 0.14
        g = self.goal[:3, 3]
        R = self.goal[:3, :3]
        return [
            _pose(R, [self.wall_x - 0.06, 0.5 * g[1] - 0.1, above]),
            _pose(R, [g[0] + 0.015, g[1], above]),
            _pose(R, [g[0] + 0.015, g[1], g[2] + 0.05]),
            self.goal.copy(),
        ]

    def expert(self, env):
        from tactic_data.sim.policies import WaypointFollower

        return WaypointFollower(self.tracker, self.waypoints(), tolerance=0.02)

    def random_play(self, env):
        from tactic_data.sim.policies import RandomPlay

        g = self.goal[:3, 3]
        lo = np.array([self.wall_x - 0.15, g[1] - 0.25, self.wall_top - 0.05])
        hi = np.array([g[0] + 0.08, g[1] + 0.25, self.wall_top + 0.25])
        return RandomPlay(self.tracker, env.np_random_policy, lo, hi, self.goal[:3, :3], nominal=self.waypoints())
