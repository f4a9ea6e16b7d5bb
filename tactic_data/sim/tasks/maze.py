"""3d_maze: a wall and pillars between the arm and an end-effector goal pose behind the wall.

The goal lies low and close behind the wall (the wrist, 4.4-5.4 cm in radius with its pads, ends 0-2 cm
from the wall's back face), so the arm works against the wall and pillars: whole-arm contact is part of
the task (the skin and ``f_safe`` violations measure it). The scripted expert (:class:`WallSlider`)
reaches over the top, comes down beside the goal, leans its wrist pads on the wall's back face and
slides along it onto the goal, regulating the pad force with the skin; where the goal lies low the
wrist's upper pads also rest on the wall's top edge. Success: tool within
``goal_position_tol`` and ``goal_angle_tol_deg`` of the goal pose. Progress ξ = (tool-to-goal distance,
tool-to-goal angle).
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

import numpy as np

from scipy.spatial.transform import Rotation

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
PAD_REACH = 0.051  # m, farthest a wrist pad reaches from the tool axis (flat pads tangent to the ring)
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
        return WallSlider(self)

    def random_play(self, env):
        from tactic_data.sim.policies import RandomPlay

        g = self.goal[:3, 3]
        lo = np.array([self.wall_x - 0.15, g[1] - 0.25, self.wall_top - 0.05])
        hi = np.array([g[0] + 0.08, g[1] + 0.25, self.wall_top + 0.25])
        return RandomPlay(self.tracker, env.np_random_policy, lo, hi, self.goal[:3, :3], nominal=self.waypoints())


class WallSlider:
    """Expert: over the wall, down behind it beside the goal, lean the wrist pads on the wall's back face
    and slide along it onto the goal, holding the contact with the skin.

    Phases: 0 up in front of the wall; 1 across above it to a point ``clear`` m behind the goal (away
    from the wall) and ``side`` m beside it (towards the middle, between the goal and a pillar); 2 down
    there, low enough that the wrist pads (0.09-0.14 m above the tool) face the wall below its top edge;
    3 (skipped when a pad already touches on the way down: the upper wrist pads on the wall's top edge
    when the goal lies low) towards the wall, at 0.1 m/s until the pads are within 5 mm of the face and then at
    ``approach_speed``, until a pad reads ``f_touch`` N; 4 along the face onto the
    goal at ``slide_speed``, while an admittance on the tool's x (towards / away from the wall) holds the
    largest pad force near ``f_lean`` N. The tracker's own skin term backs off any pad above
    ``force_ref`` N along its normal.
    """

    def __init__(self, task: MazeTask, clear: float = 0.08, side: float = 0.05, approach_speed: float = 0.015,
                 slide_speed: float = 0.05, f_touch: float = 0.5, f_lean: float = 5.0,
                 admittance: float = 0.0003, dt: float = 0.025):
        self.task = task
        self.force_ref = 2.0 * f_lean
        self.tracker = ToolTracker(posture=HOME, max_speed=0.25, force_ref=self.force_ref)
        self.approach_speed = approach_speed
        g, R = task.goal[:3, 3], task.goal[:3, :3]
        self.g, self.R = g, R
        self.back = task.wall_x + WALL_THICKNESS
        s = -np.sign(g[1]) if abs(g[1]) > 1e-6 else 1.0
        above = task.wall_top + 0.14
        x0 = self.back + clear
        self.start = np.array([g[1] + s * side, min(g[2], task.wall_top - 0.11)])  # (y, z) of the lean
        self.plan = [
            (_pose(R, [task.wall_x - 0.06, 0.5 * g[1] - 0.1, above]), 0.05),
            (_pose(R, [x0, self.start[0], above]), 0.03),
            (_pose(R, [x0, *self.start]), 0.015),
        ]
        self.slide_speed, self.dt = slide_speed, dt
        self.f_touch, self.f_lean, self.admittance = f_touch, f_lean, admittance
        self.phase = 0
        self.x_lean = x0
        self.s = 0.0  # progress of the slide, 0..1
        self.offset = np.zeros(3)  # lean offset of the tool set point, m
        self.away = np.array([1.0, 0.0, 0.0])  # direction that backs the pressing pad off
        self.f_held, self.hold = 0.0, 0.6
        self.elapsed = 0.0

    def __call__(self, obs: dict) -> np.ndarray:
        q = np.asarray(obs["q"], float)
        forces = np.asarray(obs["tactile"], float)
        T = self.tracker.tool_pose(q)
        self.elapsed += self.dt
        f = float(forces.max())
        if self.phase < 3:
            target, tol = self.plan[self.phase]
            if np.linalg.norm(T[:3, 3] - target[:3, 3]) < tol or self.elapsed > 4.0:
                self.phase += 1
                self.elapsed = 0.0
                self.x_lean = T[0, 3]
            elif self.phase == 2 and f >= self.f_touch:  # a low goal: the wrist landed on the top edge
                self.phase, self.x_lean = 4, T[0, 3]
                self.start = np.array([T[1, 3], T[2, 3]])
        if self.phase < 3:
            return self.tracker(q, self.plan[self.phase][0], forces=forces)
        if self.phase == 3:  # the set point moves in, fast until the pads are near the face, then slowly
            near = self.x_lean < self.back + PAD_REACH + 0.005
            self.x_lean -= (self.approach_speed if near else 0.1) * self.dt
            if f < self.f_touch and self.x_lean > self.g[0] - 0.022:
                return self.tracker(q, _pose(self.R, [self.x_lean, *self.start]), forces=forces)
            self.phase = 4
            self.x_lean = T[0, 3]
        # slide the (y, z) set point towards the goal. Admittance: the lean offset moves towards the wall
        # while the pads read less than f_lean and out along the pressing pad's normal when more (the wall's
        # face or its top edge); the force is peak-held so that a pad flickering off contact does not
        # read as free space.
        self.f_held = max(f, self.hold * self.f_held)
        length = float(np.linalg.norm(self.g[1:] - self.start))
        self.s = min(1.0, self.s + self.slide_speed * self.dt / max(length, 1e-6))
        away = np.array([1.0, 0.0, 0.0])
        if f > 0.0:
            away = -np.asarray(self.tracker.kin.compute(q, jacobians=False).taxel_normals)[int(forces.argmax())]
            self.away = away
        elif self.f_held > 0.0:
            away = self.away
        self.offset += float(np.clip(self.admittance * (self.f_held - self.f_lean), -0.001, 0.0015)) * away
        self.offset[1:] = np.clip(self.offset[1:], -0.015, 0.015)
        p = np.array([self.x_lean, *(self.start + self.s * (self.g[1:] - self.start))]) + self.offset
        p[0] = float(np.clip(p[0], self.g[0] - 0.022, self.g[0] + 0.02))
        self.offset[0] = p[0] - self.x_lean
        return self.tracker(q, _pose(self.R, p), forces=forces)
