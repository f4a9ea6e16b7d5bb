"""Rollout models: from the current state and N sampled action sequences to predicted signals per step.

A rollout model is ``model(ctx, u) -> Rollout`` with ``u`` of shape (N, H, 7). The kinematic model
integrates joint velocities and evaluates BatchedKinematics along the horizon; a learned model (the world
model issue) registers another name, fills ``Rollout.extras`` (latents, decoded forces) and may reuse the
kinematic one for the analytic signals.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import torch

from tactic_data.robot import BatchedKinematics
from tactic_deploy.registry import Registry

if TYPE_CHECKING:
    from tactic_deploy.mppi import PlanContext

ROLLOUTS: Registry["RolloutModel"] = Registry("rollout model")


@dataclass
class Rollout:
    """Predicted signals for N particles over H steps (index i is the state AFTER action i)."""

    u: torch.Tensor  # (N, H, 7) the actions rolled out
    q: torch.Tensor  # (N, H, 7) joint positions q_{t+1..t+H}
    tool_pose: torch.Tensor  # (N, H, 4, 4)
    normal_displacement: torch.Tensor  # (N, H, K_t) Δxⁿ_k = Jⁿ_k(q_{i-1}) Δq_i of the active pads (> 0: into contact)
    extras: dict[str, torch.Tensor] = field(default_factory=dict)  # model-specific signals (latents, ...)

    @property
    def tool_positions(self) -> torch.Tensor:
        return self.tool_pose[..., :3, 3]


class RolloutModel:
    def __call__(self, ctx: "PlanContext", u: torch.Tensor) -> Rollout:
        raise NotImplementedError


@ROLLOUTS.register("kinematic")
class KinematicRollout(RolloutModel):
    """q_{i} = q_{i-1} + u_i Δt; tool pose and the active pads' normal rows from BatchedKinematics."""

    def __init__(self, kinematics: BatchedKinematics, dt: float):
        self.kin = kinematics
        self.dt = dt

    def __call__(self, ctx: "PlanContext", u: torch.Tensor) -> Rollout:
        dq = u * self.dt  # (N, H, 7)
        q = ctx.q + torch.cumsum(dq, dim=1)  # (N, H, 7)
        contacts = ctx.contacts
        if contacts.n_active == 0:
            tool = self.kin.tool_pose(q)
            dxn = q.new_zeros(*q.shape[:2], 0)
        else:
            kin = self.kin(q, taxels=contacts.active, links=False, tool_jacobian=False)
            tool = kin.tool_pose
            rows = (kin.taxel_normals.unsqueeze(-2) @ kin.taxel_jacobians).squeeze(-2)  # (N, H, K, 7)
            # Step i moves with the rows at its start: the measured ones for i = 1, the rollout's after.
            rows0 = contacts.normal_rows.expand(q.shape[0], 1, *contacts.normal_rows.shape)
            rows_start = torch.cat([rows0, rows[:, :-1]], dim=1)
            dxn = (rows_start @ dq.unsqueeze(-1)).squeeze(-1)  # (N, H, K)
        return Rollout(u=u, q=q, tool_pose=tool, normal_displacement=dxn)
