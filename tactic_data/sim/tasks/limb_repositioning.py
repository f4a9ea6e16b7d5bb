"""limb_repositioning: bring the manikin's near arm from an abducted pose to a goal configuration.

Progress ξ = (near shoulder abduction, near elbow flexion) in rad. Success: both within
``tolerance_deg`` of the goal, held for ``hold_seconds``. The expert lowers its wrist beside the arm on
the outer side and sweeps it in an arc about the shoulder, leading the arm by a few degrees (feedback on
ξ), until the abduction reaches the goal.
"""

from __future__ import annotations

import numpy as np

from tactic_data.robot import gen3
from tactic_data.sim.config import LimbRepositioningTaskConfig
from tactic_data.sim.ik import ToolTracker
from tactic_data.sim.manikin import BED_TOP
from tactic_data.sim.tasks.base import register_task
from tactic_data.sim.tasks.side_rollover import DOWN, HOME, ManikinTask
from tactic_data.sim.world import World


@register_task
class LimbRepositioningTask(ManikinTask):
    name = "limb_repositioning"
    config_class = LimbRepositioningTaskConfig
    progress_names = ("shoulder_abduction_rad", "elbow_flexion_rad")

    def __init__(self, cfg: LimbRepositioningTaskConfig):
        super().__init__(cfg)
        self.hold_seconds = cfg.hold_seconds
        self.tracker = ToolTracker(posture=HOME, max_speed=0.12, force_ref=15.0)
        self.q_start_nominal = self.tracker.solve(HOME, gen3.homogeneous(DOWN, [0.30, -0.10, 0.45]))
        self.goal = np.zeros(2)

    def bind(self, world: World) -> None:
        super().bind(world)
        self.upper_geom = world.model.geom("manikin_near_upper_arm").id

    def reset(self, world: World, rng: np.random.Generator) -> None:
        c = self.cfg
        start = np.radians(rng.uniform(*c.start_abduction_deg))
        self.place_manikin(world, rng, {"near_shoulder": start})
        self.goal = np.array([np.radians(rng.uniform(*c.goal_abduction_deg)), np.radians(c.goal_elbow_deg)])
        q = self.q_start_nominal + rng.uniform(-c.start_noise, c.start_noise, gen3.N_JOINTS)
        world.reset_arm(q)

    def progress(self, world: World) -> np.ndarray:
        return np.array([self.joint_angle(world, "near_shoulder"), self.joint_angle(world, "near_elbow")])

    def condition(self, world: World) -> bool:
        return bool(np.all(np.abs(self.progress(world) - self.goal) <= np.radians(self.cfg.tolerance_deg)))

    def info(self, world: World) -> dict:
        return {"goal_progress": self.goal.copy()}

    def arm_line(self, world: World) -> tuple[np.ndarray, np.ndarray]:
        """(shoulder end, unit direction) of the near upper arm, world frame."""
        d = world.data
        R = d.geom_xmat[self.upper_geom].reshape(3, 3)
        half = world.model.geom_size[self.upper_geom][1]
        axis = R[:, 2]
        centre = d.geom_xpos[self.upper_geom]
        shoulder = centre + half * axis  # fromto runs shoulder -> elbow; the geom's z points elbow-wards
        direction = -axis
        if direction @ self.body_axis > 0:  # make it point from the shoulder towards the hand
            shoulder, direction = centre - half * axis, axis
        return shoulder, direction

    def expert(self, env):
        return ArcSweeper(self, env.world, self.tracker)

    def random_play(self, env):
        from tactic_data.sim.policies import RandomPlay

        shoulder, direction = self.arm_line(env.world)
        p = shoulder + 0.2 * direction
        # Around and over the arm, mostly above it: the arm gets nudged, rarely swept to the goal.
        lo = np.array([p[0] - 0.15, p[1] - 0.2, BED_TOP + 0.08])
        hi = np.array([p[0] + 0.2, p[1] + 0.2, BED_TOP + 0.35])
        return RandomPlay(self.tracker, env.np_random_policy, lo, hi, DOWN,
                          nominal=[gen3.homogeneous(DOWN, [p[0] - 0.08, p[1], BED_TOP + 0.1])])


class ArcSweeper:
    """Expert: above the arm's outer side -> down beside it -> sweep about the shoulder to the goal."""

    lead = 0.3  # rad the pusher runs ahead of the arm

    def __init__(self, task: LimbRepositioningTask, world: World, tracker: ToolTracker):
        self.task, self.tracker = task, tracker
        self.shoulder, _ = task.arm_line(world)
        self.reach = 0.21  # m from the shoulder: just above the elbow
        self.clearance = 0.04 + 0.045 + 0.01  # arm radius + wrist radius + margin
        self.height = BED_TOP + 0.045
        self.phase = 0
        self.sign = -1.0  # the near arm abducts towards -x (about -z)

    def point(self, abduction: float) -> np.ndarray:
        """Pusher position at the outer side of an arm at ``abduction`` (about the shoulder)."""
        axis = self.task.body_axis
        lateral = np.cross(axis, [0.0, 0.0, 1.0])
        u = -np.cos(abduction) * axis + self.sign * np.sin(abduction) * lateral  # shoulder -> hand
        outer = self.sign * np.cos(abduction) * lateral + np.sin(abduction) * axis  # towards larger abduction
        outer = -outer if outer @ u > 1e-9 else outer
        p = self.shoulder + self.reach * u + self.clearance * (outer / np.linalg.norm(outer))
        return p

    def __call__(self, obs: dict) -> np.ndarray:
        q = np.asarray(obs["q"], float)
        tool = self.tracker.tool_pose(q)[:3, 3]
        a = float(obs["progress"][0])
        goal = float(self.task.goal[0])
        if self.phase == 0:
            target = self.point(a + 0.15)
            target[2] = self.height + 0.15
            if np.linalg.norm(tool - target) < 0.03:
                self.phase = 1
        elif self.phase == 1:
            target = self.point(a + 0.15)
            target[2] = self.height
            if np.linalg.norm(tool - target) < 0.02:
                self.phase = 2
        else:
            target = self.point(max(goal, a - self.lead) + 0.02)
            target[2] = self.height
        return self.tracker(q, gen3.homogeneous(DOWN, target), forces=obs.get("tactile"))
