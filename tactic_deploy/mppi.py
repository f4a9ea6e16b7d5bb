"""The contact-aware MPPI planner (seed A, C, E; DESIGN.md §7): one method per phase.

    plan(q, forces, goal) = observe → sample → project → roll out → score → rescore → update → select

The pieces are looked up in registries from the configs: the sampler (``mppi.sampling.name``), the
rollout model, the cost terms and the rescoring step (``controller.*``), so a learned world model plugs
in latent rollouts, its decoder costs, two-fidelity rescoring and a terminal value by registering them.

Safety: every returned action is finite and within the action limits; a NaN/inf measurement, a missing
force reading or a NaN cost makes the planner return zero velocity (hold) with the reason.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from tactic_data.robot import N_TAXELS, BatchedKinematics, Kinematics, gen3
from tactic_deploy.config import ControllerConfig, MPPIConfig
from tactic_deploy.contacts import ContactState, contact_state
from tactic_deploy.costs import COSTS, CostTerm, TermCost
from tactic_deploy.registry import Registry
from tactic_deploy.rollout import ROLLOUTS, Rollout
from tactic_deploy.safety import ProjectionInfo, SafetyProjector
from tactic_deploy.sampling import SAMPLERS

RESCORERS: Registry["Rescorer"] = Registry("rescoring")


@dataclass
class GoalPose:
    """End-effector target: position (3,) and optionally a rotation (3, 3), base frame."""

    position: torch.Tensor
    rotation: torch.Tensor | None = None


@dataclass
class PlanContext:
    """Everything the phases of one planning step share."""

    q: torch.Tensor  # (7,)
    forces: torch.Tensor  # (22,)
    contacts: ContactState
    goal: GoalPose | None
    action_std: torch.Tensor  # (7,)
    posture: torch.Tensor | None = None  # (7,) posture reference (the first measured q since reset)
    extras: dict = field(default_factory=dict)  # observation-side inputs of learned models (latents, goal latent)


@dataclass
class PlanResult:
    """What one planning step decided, and why (everything a log or a rerun view needs)."""

    actions: np.ndarray  # (m, 7) joint velocities to execute (zeros when holding)
    hold: bool = False  # True: the planner refused to move (see reason)
    reason: str = ""  # why it holds ("" when it does not)
    costs: torch.Tensor | None = None  # (N,) total cost of each particle
    weights: torch.Tensor | None = None  # (N,) MPPI weights
    best: int = 0  # index of the cheapest particle
    terms_best: dict[str, float] = field(default_factory=dict)  # per-term discounted cost of the best particle
    terms_mean: dict[str, float] = field(default_factory=dict)  # ... averaged over the particles
    rollout: Rollout | None = None  # the sampled rollouts (tool paths for drawing)
    nominal_q: np.ndarray | None = None  # (H, 7) joint positions along the updated nominal (q + Σ u dt)
    projection: dict = field(default_factory=dict)  # summary of the safety projection
    n_active: int = 0  # |K_t|
    n_safe: int = 0  # |K_safe|
    timings_ms: dict[str, float] = field(default_factory=dict)  # per phase

    @property
    def nominal_tool_path(self) -> np.ndarray | None:
        """(H, 3) tool positions along the updated nominal (computed on demand: drawing only, not planning)."""
        if self.nominal_q is None:
            return None
        return _tool_positions(self.nominal_q)


_KIN_NP = None


def _tool_positions(q: np.ndarray) -> np.ndarray:
    global _KIN_NP
    if _KIN_NP is None:
        _KIN_NP = BatchedKinematics(dtype=torch.float64, limits="ignore")
    with torch.inference_mode():
        return _KIN_NP.tool_pose(torch.as_tensor(q, dtype=torch.float64))[:, :3, 3].numpy()


class Rescorer:
    """Replaces some particles' costs with a more expensive model's (two-fidelity top-M). Default: none."""

    def __call__(self, planner: "MPPI", ctx: PlanContext, u: torch.Tensor, rollout: Rollout,
                 costs: torch.Tensor) -> torch.Tensor:
        return costs


RESCORERS.register("none")(Rescorer)


def action_std_from_dataset(root: str) -> list[float]:
    """Per-joint std of the ``action`` feature from a LeRobot dataset's meta/stats.json."""
    path = Path(root) / "meta" / "stats.json"
    if not path.is_file():
        raise FileNotFoundError(f"no LeRobot stats at {path} (mppi.action_std_dataset)")
    std = json.loads(path.read_text()).get("action", {}).get("std")
    if std is None or len(std) != gen3.N_JOINTS:
        raise ValueError(f"{path} has no 7-D action std")
    return [max(float(s), 1e-3) for s in std]


class MPPI:
    """Contact-aware MPPI over joint-velocity sequences. ``plan`` returns the next ``execute`` actions."""

    def __init__(self, cfg: MPPIConfig, controller: ControllerConfig | None = None):
        self.cfg = cfg
        self.controller = controller or ControllerConfig()
        if cfg.dtype not in ("float32", "float64"):
            raise ValueError(f"mppi.dtype must be float32 or float64, got {cfg.dtype!r}")
        if not 1 <= cfg.execute <= cfg.horizon:
            raise ValueError(f"mppi.execute must be in [1, horizon={cfg.horizon}], got {cfg.execute}")
        if cfg.n_particles < 1 or cfg.temperature <= 0:
            raise ValueError("mppi.n_particles must be >= 1 and mppi.temperature > 0")
        if cfg.threads > 0:
            torch.set_num_threads(cfg.threads)
        self.dtype, self.device = getattr(torch, cfg.dtype), torch.device(cfg.device)
        std = action_std_from_dataset(cfg.action_std_dataset) if cfg.action_std_dataset else cfg.action_std
        if len(std) != gen3.N_JOINTS or min(std) <= 0:
            raise ValueError(f"mppi.action_std needs 7 positive values, got {std}")
        self.action_std = self._t(std)
        self.u_max = self._t(gen3.velocity_limits() * cfg.velocity_fraction)
        self.kin = BatchedKinematics(dtype=self.dtype, device=self.device, limits="ignore")
        self.kin_measured = Kinematics(limits="ignore")  # the measured configuration only (one q: Pinocchio)
        self.rollout_model = ROLLOUTS.build(self.controller.rollout, self.kin, cfg.dt)
        self.sampler = SAMPLERS.build(cfg.sampling.name, cfg.sampling, self.action_std)
        self.terms: list[CostTerm] = [COSTS.build(n, cfg.costs, self.dtype, self.device)
                                      for n in self.controller.costs]
        self.rescorer = RESCORERS.build(self.controller.rescoring)
        self.discount = cfg.costs.gamma ** torch.arange(cfg.horizon, dtype=self.dtype, device=self.device)
        self.generator = torch.Generator(device=self.device).manual_seed(cfg.seed)
        self.reset()

    def _t(self, x) -> torch.Tensor:
        return torch.as_tensor(np.asarray(x, dtype=np.float64), dtype=self.dtype, device=self.device)

    def reset(self, episode_seed: int | None = None) -> None:
        """Forget the warm start (a new episode); with ``episode_seed`` the noise restarts from
        (mppi.seed, episode_seed), so an episode replays the same whatever ran before it."""
        if episode_seed is not None:
            self.generator.manual_seed(int(np.random.SeedSequence([self.cfg.seed, episode_seed]).generate_state(1)[0]))
        self.nominal = torch.zeros(self.cfg.horizon, gen3.N_JOINTS, dtype=self.dtype, device=self.device)
        self.posture: torch.Tensor | None = None

    def hold(self, reason: str, **extra) -> PlanResult:
        self.nominal.zero_()  # restart from rest: the warm start is stale after a hold
        return PlanResult(actions=np.zeros((self.cfg.execute, gen3.N_JOINTS)), hold=True, reason=reason, **extra)

    # ---- phases ------------------------------------------------------------------------------------
    def observe(self, q, forces, goal: GoalPose | None, extras: dict | None = None) -> PlanContext | str:
        """Validate the measurement and build the contact geometry; a string is a reason to hold."""
        if q is None or forces is None:
            return "missing joint or force reading"
        q, forces = self._t(q), self._t(forces)
        if q.shape != (gen3.N_JOINTS,) or forces.shape != (N_TAXELS,):
            return f"bad measurement shapes q {tuple(q.shape)} forces {tuple(forces.shape)}"
        if not bool(torch.isfinite(q).all()):
            return "joint reading contains NaN/inf"
        if not bool(torch.isfinite(forces).all()):
            return "force reading contains NaN/inf (a missing pad)"
        s, c = self.cfg.sampling, self.cfg.safety
        contacts = contact_state(q, forces, self.kin_measured, s.f_min, s.f_sat, c.f_safe, c.k_max)
        if self.posture is None:
            self.posture = q.clone()
        return PlanContext(q=q, forces=forces, contacts=contacts, goal=goal, action_std=self.action_std,
                           posture=self.posture, extras=extras or {})

    def sample(self, ctx: PlanContext) -> torch.Tensor:
        """(N, H, 7) sequences around the warm-started nominal (particle 0), within the action limits."""
        u = self.sampler.sample(self.nominal, self.cfg.n_particles, ctx.contacts, self.generator)
        return torch.maximum(torch.minimum(u, self.u_max), -self.u_max)

    def projector(self, ctx: PlanContext) -> SafetyProjector | None:
        c, contacts = self.cfg.safety, ctx.contacts
        if not c.enabled or contacts.safe.numel() == 0:
            return None
        A = contacts.normal_rows[contacts.safe]  # (K_s, 7): n_kᵀ J_k
        b = torch.full((A.shape[0],), -c.v_sep, dtype=self.dtype, device=self.device)
        return SafetyProjector(A, b, eps=c.eps)

    def project(self, u: torch.Tensor, projector: SafetyProjector | None) -> tuple[torch.Tensor, ProjectionInfo | None]:
        """Every action of every particle onto {n_kᵀ J_k u ≤ −v_sep, k ∈ K_safe}: one batched solve."""
        if projector is None:
            return u, None
        return projector.project(u)

    def roll_out(self, ctx: PlanContext, u: torch.Tensor) -> Rollout:
        return self.rollout_model(ctx, u)

    def score(self, ctx: PlanContext, rollout: Rollout) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Total discounted cost (N,) and each term's discounted weighted total (N,)."""
        factor = self.cfg.costs.infeasible_factor
        per_term: dict[str, torch.Tensor] = {}
        for term in self.terms:
            tc: TermCost = term.evaluate(rollout, ctx)
            total = torch.zeros(rollout.u.shape[0], dtype=self.dtype, device=self.device)
            if tc.per_step is not None:
                c = tc.per_step
                if tc.infeasible is not None:
                    c = torch.where(tc.infeasible, c * factor, c)  # infeasible steps ×1000 (seed E-E)
                total = total + (c * self.discount).sum(-1)
            if tc.terminal is not None:
                total = total + tc.terminal
            per_term[term.name] = term.weight * total
        costs = torch.stack(list(per_term.values())).sum(0) if per_term else torch.zeros(rollout.u.shape[0])
        return costs, per_term

    def update(self, u: torch.Tensor, costs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """w = softmax(−(J − min J)/λ); ū = Σ w u."""
        w = torch.softmax(-(costs - costs.min()) / self.cfg.temperature, dim=0)
        return torch.einsum("n,nhj->hj", w, u), w

    def select(self, nominal: torch.Tensor, projector: SafetyProjector | None) -> torch.Tensor:
        """The executed actions: the updated nominal, projected again (a weighted mean of projected actions
        is feasible up to the ridge) and clipped to the limits; the warm start shifts by m."""
        if projector is not None:
            nominal, _ = projector.project(nominal)
        nominal = torch.maximum(torch.minimum(nominal, self.u_max), -self.u_max)
        m = self.cfg.execute
        self.nominal = torch.cat([nominal[m:], nominal[-1:].expand(m, -1)], dim=0)
        return nominal

    # ---- one planning step ----------------------------------------------------------------------------
    @torch.inference_mode()
    def plan(self, q, forces, goal: GoalPose | None = None, extras: dict | None = None) -> PlanResult:
        times: dict[str, float] = {}
        t = time.perf_counter()

        def lap(name: str) -> None:
            nonlocal t
            now = time.perf_counter()
            times[name] = (now - t) * 1e3
            t = now

        ctx = self.observe(q, forces, goal, extras)
        if isinstance(ctx, str):
            return self.hold(ctx)
        lap("observe")
        u = self.sample(ctx)
        lap("sample")
        projector = self.projector(ctx)
        u, pinfo = self.project(u, projector)
        lap("project")
        rollout = self.roll_out(ctx, u)
        lap("rollout")
        costs, per_term = self.score(ctx, rollout)
        costs = self.rescorer(self, ctx, u, rollout, costs)
        lap("score")
        n_active, n_safe = ctx.contacts.n_active, int(ctx.contacts.safe.numel())
        if not bool(torch.isfinite(costs).all()):
            bad = int((~torch.isfinite(costs)).sum())
            terms = [n for n, c in per_term.items() if not bool(torch.isfinite(c).all())]
            return self.hold(f"non-finite cost in {bad} particles (terms {terms})", n_active=n_active, n_safe=n_safe)
        nominal, w = self.update(u, costs)
        nominal = self.select(nominal, projector)
        lap("update")
        actions = nominal[: self.cfg.execute]
        if not bool(torch.isfinite(actions).all()):  # cannot happen with finite costs; never send it anyway
            return self.hold("non-finite action", n_active=n_active, n_safe=n_safe)
        best = int(costs.argmin())
        nominal_q = ctx.q + torch.cumsum(nominal * self.cfg.dt, 0)
        lap("select")
        return PlanResult(
            actions=actions.double().cpu().numpy(), costs=costs, weights=w, best=best,
            terms_best={k: float(v[best]) for k, v in per_term.items()},
            terms_mean={k: float(v.mean()) for k, v in per_term.items()},
            rollout=rollout, nominal_q=nominal_q.double().cpu().numpy(),
            projection=self._projection_summary(pinfo), n_active=n_active, n_safe=n_safe, timings_ms=times,
        )

    @staticmethod
    def _projection_summary(info: ProjectionInfo | None) -> dict:
        if info is None:
            return {"constraints": 0}
        return {"constraints": info.n_constraints, "moved": int(info.moved.sum()),
                "infeasible": int(info.infeasible.sum()), "max_violation": float(info.max_violation.max())}
