"""Rollout cost terms (seed E). Each term maps a rollout to a per-step cost (N, H) and optionally a
per-step infeasibility mask (the term counts x ``infeasible_factor`` there) or a terminal cost (N,).

Terms register by name in :data:`COSTS`; the controller config lists which ones a controller uses, the
``mppi.costs.<name>`` section holds each term's weight and parameters. The world model adds ``goal_latent``,
``force_decoder`` and ``value`` the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np
import torch

from tactic_data.robot import gen3
from tactic_deploy.config import CostsConfig
from tactic_deploy.registry import Registry
from tactic_deploy.rollout import Rollout
from tactic_deploy.spring import SpringFit, propagate_compression

if TYPE_CHECKING:
    from tactic_deploy.mppi import PlanContext

COSTS: Registry["CostTerm"] = Registry("cost term")


@dataclass
class TermCost:
    per_step: torch.Tensor | None = None  # (N, H) unweighted c_term at each step
    infeasible: torch.Tensor | None = None  # (N, H) bool: steps where the term is infeasible
    terminal: torch.Tensor | None = None  # (N,) unweighted terminal cost (e.g. −V)


class CostTerm:
    """A weighted term of the rollout cost. Subclasses implement :meth:`evaluate`."""

    name = ""

    def __init__(self, costs: CostsConfig, dtype: torch.dtype, device: torch.device | str):
        section = getattr(costs, self.name, None)
        if section is None:  # a term registered by another package: its section lives in costs.extra
            section = (costs.extra or {}).get(self.name)
            if section is None or "weight" not in section:
                raise ValueError(f"cost term {self.name!r} has no config section: set mppi.costs.extra.{self.name}.weight")
            section = SimpleNamespace(**{str(k): v for k, v in section.items()})
        self.section = section
        self.weight = float(self.section.weight)
        self.dtype, self.device = dtype, device

    def evaluate(self, rollout: Rollout, ctx: "PlanContext") -> TermCost:
        raise NotImplementedError

    def tensor(self, x) -> torch.Tensor:
        return torch.as_tensor(np.asarray(x), dtype=self.dtype, device=self.device)


@COSTS.register("joint_limits")
class JointLimitCost(CostTerm):
    """Seed Eq. 2: squared violation of the soft limits (hard limits shrunk by Δq); beyond hard = infeasible."""

    name = "joint_limits"

    def __init__(self, costs, dtype, device):
        super().__init__(costs, dtype, device)
        lo, hi = gen3.position_limits(soft_continuous=True)
        margin = self.section.margin_frac * (hi - lo) / 2
        self.lo, self.hi = self.tensor(lo), self.tensor(hi)
        self.soft_lo, self.soft_hi = self.tensor(lo + margin), self.tensor(hi - margin)

    def evaluate(self, rollout, ctx):
        q = rollout.q
        c = ((q - self.soft_hi).clamp_min(0).square() + (self.soft_lo - q).clamp_min(0).square()).sum(-1)
        return TermCost(per_step=c, infeasible=((q > self.hi) | (q < self.lo)).any(-1))


@COSTS.register("self_collision")
class SelfCollisionCost(CostTerm):
    """Learned signed distance between non-adjacent links (STORM's recipe; ``tactic train-selfcoll``)."""

    name = "self_collision"

    def __init__(self, costs, dtype, device):
        super().__init__(costs, dtype, device)
        from tactic_train.selfcoll import load_selfcoll

        self.model = load_selfcoll(self.section.checkpoint or None).to(device=device, dtype=dtype).eval()
        self.model.requires_grad_(False)
        self.margin = float(self.section.margin)

    def evaluate(self, rollout, ctx):
        d = self.model.distance(rollout.q)  # (N, H) predicted minimum distance, m
        return TermCost(per_step=(self.margin - d).clamp_min(0).square() / self.margin**2, infeasible=d < 0)


@COSTS.register("ee_pose")
class EEPoseCost(CostTerm):
    """Seed Eq. 3 with separate position / orientation weights; orientation only if the goal has one."""

    name = "ee_pose"

    def __init__(self, costs, dtype, device):
        self.section = costs.ee_pose
        self.weight = 1.0  # the two weights live inside c
        self.dtype, self.device = dtype, device

    def evaluate(self, rollout, ctx):
        s = self.section
        goal = ctx.goal
        if goal is None:
            return TermCost(per_step=rollout.q.new_zeros(rollout.q.shape[:2]))
        c = s.w_position * (rollout.tool_positions - goal.position).square().sum(-1) / s.sigma_p**2
        if goal.rotation is not None:
            trace = (rollout.tool_pose[..., :3, :3] * goal.rotation).sum((-1, -2))  # tr(R_gᵀ R)
            c = c + s.w_orientation * (6.0 - 2.0 * trace).clamp_min(0) / s.sigma_R**2  # ‖I − R_gᵀR‖_F²
        return TermCost(per_step=c)


@COSTS.register("effort")
class EffortCost(CostTerm):
    """c_u = ‖u / action_std‖² / 7."""

    name = "effort"

    def evaluate(self, rollout, ctx):
        return TermCost(per_step=(rollout.u / ctx.action_std).square().mean(-1))


@COSTS.register("posture")
class PostureCost(CostTerm):
    """c = ‖q − q_ref‖² / 7 towards the posture reference (the episode's start configuration)."""

    name = "posture"

    def evaluate(self, rollout, ctx):
        if ctx.posture is None:
            return TermCost(per_step=rollout.q.new_zeros(rollout.q.shape[:2]))
        return TermCost(per_step=(rollout.q - ctx.posture).square().mean(-1))


@COSTS.register("active_force")
class ActiveForceCost(CostTerm):
    """Seed Eq. 4–8: spring forces of the active pads along the rollout, hinge-squared above F_safe."""

    name = "active_force"

    def __init__(self, costs, dtype, device):
        super().__init__(costs, dtype, device)
        s = self.section
        self.k_spr = SpringFit.load(s.spring_file).k_spr if s.spring_file else float(s.k_spr)
        self.f_safe, self.delta_max = float(s.f_safe), float(s.delta_max)

    def predicted_forces(self, rollout: Rollout, ctx: "PlanContext") -> torch.Tensor:
        """(N, H, K_t) F̂ = k_spr δ of the active pads."""
        delta0 = (ctx.contacts.active_forces / self.k_spr).clamp(0.0, self.delta_max)  # Eq. 7
        return self.k_spr * propagate_compression(delta0, rollout.normal_displacement)

    def evaluate(self, rollout, ctx):
        if ctx.contacts.n_active == 0:
            return TermCost(per_step=rollout.q.new_zeros(rollout.q.shape[:2]))
        F = self.predicted_forces(rollout, ctx)
        return TermCost(per_step=(F - self.f_safe).clamp_min(0).square().mean(-1))
