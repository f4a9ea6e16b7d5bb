"""A simulator task for the seed's Table III setting: hold a fixed tool pose while objects press on the arm.

``contact_injection`` (registered with the simulator's task registry): the arm starts at a fixed
configuration and its goal is its own start tool pose. During the episode, ``pushers`` plates each run a
schedule of pushes: pick a pad at random, appear ``approach_gap`` off it along its outward normal, then a
spring drives the plate into the pad. Each plate rides a slide joint on a mocap anchor; the joint's
spring (``push_stiffness``) pulls it towards a target that moves in at ``push_speed`` until ``depth``
past the pad's start position, holds, and moves back out. So a push's magnitude is bounded and set by the
scenario: on an arm that does not give way the plate presses with about ``push_stiffness × depth``
(16–96 N with the defaults, so some pushes exceed F_safe = 20 N and some do not); an arm that moves away
along the normal lowers it. Pad, depth and timing are drawn from the episode seed.
:meth:`ContactInjectionTask.update` moves the targets; the closed loop calls it before every control period.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.etree import ElementTree as ET

import numpy as np

from tactic_data.robot import N_TAXELS, Kinematics, gen3
from tactic_data.sim.config import TaskConfig
from tactic_data.sim.tasks.base import Task, register_task
from tactic_data.sim.world import SceneParts, World, env_geom

PUSHER_HALF = (0.025, 0.025, 0.01)  # m, half sizes of a pusher plate (z along the push)
PARKED = np.array([2.0, 2.0, 2.0])  # where idle pushers wait, far from the arm (and above the floor)


@dataclass
class ContactInjectionTaskConfig(TaskConfig):
    name: str = "contact_injection"
    episode_seconds: float = 8.0
    start_q: list[float] = field(default_factory=lambda: [0.0, 0.45, 3.14159, -1.9, 0.0, 0.95, 1.5708])  # rad
    pushers: int = 2  # boxes pressing at the same time (multi-contact)
    pads: list[int] = field(default_factory=lambda: list(range(10, N_TAXELS)))  # candidate pads (forearm, upper arm)
    depth: list[float] = field(default_factory=lambda: [0.002, 0.012])  # m past the pad's start position (magnitude)
    push_speed: float = 0.04  # m/s: speed of the plate's target towards the pad
    push_stiffness: float = 8000.0  # N/m: spring between the plate and its target (force = this x depth on a rigid arm)
    push_damping: float = 40.0  # N·s/m on the plate's slide joint (critical for the 50 g plate at 8000 N/m)
    approach_gap: float = 0.02  # m; a push starts this far off the pad
    hold_s: list[float] = field(default_factory=lambda: [0.5, 1.5])  # s at full depth
    rest_s: list[float] = field(default_factory=lambda: [0.2, 0.8])  # s between pushes of one pusher
    first_push_s: float = 0.5  # s; no push before this


@dataclass
class _Push:
    pad: int
    start_s: float
    origin: np.ndarray  # pusher centre when the push starts
    normal: np.ndarray  # the pad's outward normal at the start (the push goes along −normal)
    travel: float  # m moved towards the pad
    hold_s: float
    quat: np.ndarray

    def travel_at(self, t: float, speed: float) -> float | None:
        """How far the plate's target has moved from ``origin`` towards the pad at time t (None: push over)."""
        s = t - self.start_s
        t_in = self.travel / speed
        if s < 0 or s > 2 * t_in + self.hold_s:
            return None
        return speed * s if s < t_in else (self.travel if s < t_in + self.hold_s else self.travel - speed * (s - t_in - self.hold_s))


def _quat_z_to(n: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    rot, _ = Rotation.align_vectors([n], [[0.0, 0.0, 1.0]])
    x, y, z, w = rot.as_quat()
    return np.array([w, x, y, z])  # MuJoCo order


@register_task
class ContactInjectionTask(Task):
    name = "contact_injection"
    config_class = ContactInjectionTaskConfig
    progress_names = ("goal_distance_m", "goal_angle_rad")

    def __init__(self, cfg: ContactInjectionTaskConfig):
        super().__init__(cfg)
        if len(cfg.start_q) != gen3.N_JOINTS:
            raise ValueError(f"start_q needs {gen3.N_JOINTS} values, got {len(cfg.start_q)}")
        bad = [p for p in cfg.pads if not 0 <= p < N_TAXELS]
        if bad or not cfg.pads:
            raise ValueError(f"pads must be a non-empty list of pad indices in [0, {N_TAXELS}), got {cfg.pads}")
        self.kin = Kinematics(limits="ignore")
        self.goal = self.kin.tool_pose(np.asarray(cfg.start_q))
        self.pushes: list[list[_Push]] = []
        self.rng = np.random.default_rng(0)

    def scene(self) -> SceneParts:
        c = self.cfg
        bodies, contacts = [], []
        for i in range(c.pushers):
            anchor = ET.Element("body", name=f"pusher_anchor_{i}", mocap="true", pos=" ".join(map(str, PARKED)))
            plate = ET.SubElement(anchor, "body", name=f"pusher_{i}", gravcomp="1")
            # Slides along the anchor's −z (the anchor's z is the pad's outward normal): into the pad.
            ET.SubElement(plate, "joint", name=f"pusher_slide_{i}", type="slide", axis="0 0 -1",
                          stiffness=f"{c.push_stiffness:g}", damping=f"{c.push_damping:g}", armature="0.01")
            env_geom(plate, f"obstacle_pusher_{i}", type="box", size=" ".join(map(str, PUSHER_HALF)),
                     rgba="0.8 0.3 0.3 1", density="1000")
            bodies.append(anchor)
            contacts.append(ET.Element("exclude", body1=f"pusher_{i}", body2="world"))  # not with the floor
        return SceneParts(bodies=bodies, contacts=contacts)

    def bind(self, world: World) -> None:
        m = world.model
        self.mocap = [m.body_mocapid[m.body(f"pusher_anchor_{i}").id] for i in range(self.cfg.pushers)]
        joints = [m.joint(f"pusher_slide_{i}").id for i in range(self.cfg.pushers)]
        self.slide_q = [int(m.jnt_qposadr[j]) for j in joints]
        self.slide_v = [int(m.jnt_dofadr[j]) for j in joints]

    def _park(self, world: World, i: int) -> None:
        world.data.mocap_pos[self.mocap[i]] = PARKED
        world.model.qpos_spring[self.slide_q[i]] = 0.0
        world.data.qpos[self.slide_q[i]] = 0.0
        world.data.qvel[self.slide_v[i]] = 0.0

    def reset(self, world: World, rng: np.random.Generator) -> None:
        self.rng = rng
        self.pushes = [[] for _ in range(self.cfg.pushers)]
        self.next_start = [self.cfg.first_push_s + 0.3 * i for i in range(self.cfg.pushers)]
        self.active = [False] * self.cfg.pushers
        for i in range(self.cfg.pushers):
            self._park(world, i)
        world.reset_arm(np.asarray(self.cfg.start_q))

    def _new_push(self, world: World, t: float, busy: set[int]) -> _Push:
        c = self.cfg
        free = [p for p in c.pads if p not in busy] or list(c.pads)
        pad = int(self.rng.choice(free))
        kin = self.kin.compute(world.q, jacobians=False)
        pos, n = kin.taxel_positions[pad], kin.taxel_normals[pad]
        origin = pos + n * (PUSHER_HALF[2] + c.approach_gap)
        return _Push(pad=pad, start_s=t, origin=origin, normal=n, travel=c.approach_gap + self.rng.uniform(*c.depth),
                     hold_s=self.rng.uniform(*c.hold_s), quat=_quat_z_to(n))

    def update(self, world: World) -> None:
        """Move every plate's target to where its schedule puts it at the current simulation time."""
        c, t = self.cfg, world.time_ns * 1e-9
        for i in range(c.pushers):
            current = self.pushes[i][-1] if self.pushes[i] else None
            x = current.travel_at(t, c.push_speed) if current else None
            if x is None and t >= self.next_start[i]:
                busy = {q[-1].pad for q in self.pushes if q}
                current = self._new_push(world, t, busy)
                self.pushes[i].append(current)
                done = current.start_s + 2 * current.travel / c.push_speed + current.hold_s
                self.next_start[i] = done + self.rng.uniform(*c.rest_s)
                x = current.travel_at(t, c.push_speed)
                world.data.mocap_pos[self.mocap[i]] = current.origin  # a fresh push: the plate starts at rest
                world.data.mocap_quat[self.mocap[i]] = current.quat
                world.data.qpos[self.slide_q[i]] = 0.0
                world.data.qvel[self.slide_v[i]] = 0.0
                self.active[i] = True
            if x is None:
                if self.active[i]:
                    self._park(world, i)
                    self.active[i] = False
            else:
                world.model.qpos_spring[self.slide_q[i]] = x  # the spring pulls the plate to x along −normal

    def _errors(self, world: World) -> tuple[float, float]:
        T = world.tool_pose()
        R = self.goal[:3, :3].T @ T[:3, :3]
        return float(np.linalg.norm(T[:3, 3] - self.goal[:3, 3])), float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))

    def progress(self, world: World) -> np.ndarray:
        return np.array(self._errors(world))

    def condition(self, world: World) -> bool:
        return False  # regulation: the episode always runs its full length

    def info(self, world: World) -> dict:
        return {"goal_pose": self.goal.copy(), "pushes": sum(len(p) for p in self.pushes)}
