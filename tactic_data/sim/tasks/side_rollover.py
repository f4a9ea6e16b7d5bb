"""side_rollover: roll the supine manikin onto its side (away from the robot) and hold it there.

Progress ξ = (body turn angle, head angle) in rad: the roll of the chest's and the face's normal about the
body axis from world up (positive away from the robot). Success: turn beyond ``success_angle_deg`` held
for ``hold_seconds``. The expert lays its wrist along the near flank of the chest, presses a point of the
flank with the wrist pads and carries that material point round as the body turns (the target leads the
point, read from the chest's pose, about the body axis: feedback on ξ), then holds the body on its side.
The near arm is laid out sideways at the start, as a caregiver would, so the pushed flank is free.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tactic_data.robot import gen3
from tactic_data.sim.config import SideRolloverTaskConfig
from tactic_data.sim.ik import ToolTracker
from tactic_data.sim.manikin import BED_TOP, TORSO_RADIUS, manikin_scene, roll_angle
from tactic_data.sim.tasks.base import Task, register_task
from tactic_data.sim.world import SceneParts, World

HOME = np.deg2rad([0.0, 15.0, 180.0, -130.0, 0.0, 55.0, 90.0])
DOWN = np.diag([1.0, -1.0, -1.0])


class ManikinTask(Task):
    """Shared by the bed tasks: manikin placement, joint lookup, settling."""

    settle_steps = 400  # physics steps for the manikin to come to rest before the clock starts

    def scene(self) -> SceneParts:
        return manikin_scene(self.cfg.manikin)

    def bind(self, world: World) -> None:
        m = world.model
        self.root_qadr = m.jnt_qposadr[m.joint("manikin_root").id]
        self.torso = m.body("manikin_torso").id
        self.head = m.body("manikin_head").id
        self.manikin_joints = [j for j in range(m.njnt) if m.joint(j).name.startswith("manikin_")
                               and m.jnt_type[j] == 3]  # hinge

    def joint_angle(self, world: World, name: str) -> float:
        m = world.model
        return float(world.data.qpos[m.jnt_qposadr[m.joint(f"manikin_{name}").id]])

    def place_manikin(self, world: World, rng: np.random.Generator, joint_init: dict[str, float]) -> None:
        c = self.cfg
        d, m = world.data, world.model
        self.yaw = np.radians(rng.uniform(*c.manikin_yaw_deg))
        x, y = rng.uniform(*c.manikin_x), rng.uniform(*c.manikin_y)
        z = BED_TOP + TORSO_RADIUS * c.manikin.scale + 0.002
        a = self.root_qadr
        d.qpos[a:a + 3] = [x, y, z]
        d.qpos[a + 3:a + 7] = [np.cos(self.yaw / 2), 0.0, 0.0, np.sin(self.yaw / 2)]
        for j in self.manikin_joints:
            d.qpos[m.jnt_qposadr[j]] = 0.0
        for name, value in joint_init.items():
            d.qpos[m.jnt_qposadr[m.joint(f"manikin_{name}").id]] = value
        self.body_axis = np.array([-np.sin(self.yaw), np.cos(self.yaw), 0.0])

    def torso_pose(self, world: World) -> tuple[np.ndarray, np.ndarray]:
        d = world.data
        return d.xpos[self.torso].copy(), d.xmat[self.torso].reshape(3, 3).copy()


@register_task
class SideRolloverTask(ManikinTask):
    name = "side_rollover"
    config_class = SideRolloverTaskConfig
    progress_names = ("body_turn_rad", "head_turn_rad")

    def __init__(self, cfg: SideRolloverTaskConfig):
        super().__init__(cfg)
        self.hold_seconds = cfg.hold_seconds
        self.tracker = ToolTracker(posture=HOME, max_speed=0.12, force_ref=16.0)  # lean on the flank, gently
        self.push_depth, self.contact_angle = 0.01, np.radians(20.0)  # expert: press depth, contact height
        self.q_start_nominal = self.tracker.solve(HOME, gen3.homogeneous(DOWN, [0.30, -0.05, 0.45]))

    def reset(self, world: World, rng: np.random.Generator) -> None:
        # As a caregiver would, the near arm is laid out sideways so the flank is free to push (and the
        # pusher does not pin it as the shoulder rises).
        c = self.cfg
        self.place_manikin(world, rng, {"near_shoulder": np.radians(rng.uniform(*c.near_arm_abduction_deg)),
                                        "far_shoulder": np.radians(rng.uniform(*c.far_arm_abduction_deg))})
        q = self.q_start_nominal + rng.uniform(-self.cfg.start_noise, self.cfg.start_noise, gen3.N_JOINTS)
        world.reset_arm(q)
        self.push_offset = rng.uniform(-0.04, 0.04)  # where along the chest the expert pushes

    def progress(self, world: World) -> np.ndarray:
        d = world.data
        body = roll_angle(d.xmat[self.torso].reshape(3, 3), self.body_axis)
        head = roll_angle(d.xmat[self.head].reshape(3, 3), self.body_axis)
        return np.array([body, head])

    def condition(self, world: World) -> bool:
        return self.progress(world)[0] >= np.radians(self.cfg.success_angle_deg)

    def info(self, world: World) -> dict:
        return {"success_angle_rad": np.radians(self.cfg.success_angle_deg)}

    def expert(self, env):
        return RolloverPusher(self, env.world, self.tracker, np.radians(self.cfg.success_angle_deg) + 0.3)

    def random_play(self, env):
        from tactic_data.sim.policies import RandomPlay

        # Around the near flank with the expert's wrist orientation (laid along the body), some targets
        # near the expert's own approach and contact poses: it touches and nudges the chest, rarely rolls it.
        expert = RolloverPusher(self, env.world, self.tracker, 0.0)
        p, _ = self.torso_pose(env.world)
        lo = np.array([p[0] - 0.30, p[1] - 0.25, BED_TOP + 0.08])
        hi = np.array([p[0] - 0.05, p[1] + 0.25, BED_TOP + 0.40])
        nominal = [gen3.homogeneous(expert.R_tool, expert.clear),
                   gen3.homogeneous(expert.R_tool, expert.contact_target(env.world))]
        return RandomPlay(self.tracker, env.np_random_policy, lo, hi, expert.R_tool, nominal=nominal)


class RolloverPusher:
    """Expert: lay the wrist beside the chest's near flank -> press a point of the flank and carry it along
    as the body turns: the target is that material point (read from the measured chest pose) turned a
    further ``lead`` about the body axis, so the pads move with the surface (no drag against the turn)
    and push it round -> hold the body on its side once the turn reaches the target.

    The wrist lies horizontal along the body (tool pointing towards the head): the pads around the wrist
    press the flank, so the contact is on instrumented skin.
    """

    lead = 0.15  # rad the push point leads its material point

    def __init__(self, task: SideRolloverTask, world: World, tracker: ToolTracker, target_turn: float):
        self.task, self.world, self.tracker, self.target_turn = task, world, tracker, target_turn
        p, R = task.torso_pose(world)
        self.along = task.body_axis
        self.lateral = np.cross(self.along, [0.0, 0.0, 1.0])
        up = np.array([0.0, 0.0, 1.0])
        self.R_tool = np.column_stack([up, self.lateral, self.along])  # tool z along the body, to the head
        r = TORSO_RADIUS * task.cfg.manikin.scale
        a = task.contact_angle  # contact point above the widest point of the near flank
        normal = -np.cos(a) * self.lateral + np.sin(a) * up  # outward normal there
        # wrist_2 pad centre (0.115 m behind the flange) pressed push_depth into the flank
        pads = p + task.push_offset * self.along + (r + 0.044 - task.push_depth) * normal
        self.pads_local = R.T @ (pads - p)  # a point fixed in the chest frame
        self.clear = pads + 0.06 * normal + 0.115 * self.along
        self.phase = 0
        self.lead_now = 0.0

    def contact_target(self, world: World, lead: float = 0.0) -> np.ndarray:
        """Tool position that puts the wrist pads on the material push point, turned ``lead`` further."""
        p, R = self.task.torso_pose(world)
        pads = p + Rotation.from_rotvec(lead * self.along).apply(R @ self.pads_local)
        return pads + 0.115 * self.along

    def __call__(self, obs: dict) -> np.ndarray:
        q = np.asarray(obs["q"], float)
        tool = self.tracker.tool_pose(q)[:3, 3]
        turn = float(obs["progress"][0])
        if self.phase == 0:  # above the approach point
            target = self.clear + [0.0, 0.0, 0.15]
            if np.linalg.norm(tool - target) < 0.03:
                self.phase = 1
        elif self.phase == 1:  # down beside the flank, clear of it
            target = self.clear
            if np.linalg.norm(tool - target) < 0.02:
                self.phase = 2
        if self.phase == 2:  # carry the flank round; stop leading once the turn is reached
            want = self.lead if turn < self.target_turn else 0.0
            self.lead_now += float(np.clip(want - self.lead_now, -0.01, 0.01))
            target = self.contact_target(self.world, self.lead_now)
        return self.tracker(q, gen3.homogeneous(self.R_tool, target), forces=obs.get("tactile"))
