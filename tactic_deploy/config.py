"""Config schemas of the planner and the controller (values in conf/mppi/*.yaml and conf/controller/*.yaml).

The dataclass defaults are the seed's values (Table I, Table II, section E) so ``MPPIConfig()`` without
Hydra is the configured default. Registered with Hydra's ConfigStore so a mistyped key fails at start.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tactic_data.robot import gen3
from tactic_data.stage import register_schema


@dataclass
class SamplingConfig:
    """Contact-aware action sampling (seed C-A, C-B; DESIGN.md §7)."""

    name: str = "contact_aware"  # sampler registry: contact_aware (G_force / G_null shaping) or gaussian
    sigma_force: float = 1.0  # noise scale along the contact-normal directions (G_force)
    sigma_null: float = 0.7  # noise scale in the contact null space (G_null)
    sigma_min: float = 0.1  # isotropic floor so no direction has less than this (per-joint action std units)
    f_min: float = 2.0  # N; pads at or above this force form the active contact set K_t
    f_sat: float = 30.0  # N; rho_k = min(1, f_k / f_sat)
    eps: float = 1e-4  # ridge on J~ J~ᵀ in the Cholesky solve


@dataclass
class SafetyConfig:
    """Safety projection QP (seed C-C) applied to every sampled action."""

    enabled: bool = True  # project the samples (the ablation turns this off)
    f_safe: float = 20.0  # N; pads at or above this force get a separation constraint
    k_max: int = 6  # at most this many constraints (the largest forces); 2^k_max active sets
    v_sep: float = 0.05  # m/s; required separation speed along the pad's outward normal: n_kᵀ J_k u <= -v_sep
    # (not in the seed; chosen on the contact-injection ablation like Table II: 0.02 m/s let forces linger)
    eps: float = 1e-4  # ridge of the closed-form equality-constrained solves


@dataclass
class JointLimitCostConfig:
    weight: float = 1000.0  # lambda_lim (seed Eq. 1)
    margin_frac: float = 0.05  # soft margin Δq = margin_frac * (q_max - q_min) / 2 (seed Eq. 2)


@dataclass
class SelfCollisionCostConfig:
    weight: float = 1000.0  # lambda_coll (seed Eq. 1)
    checkpoint: str = ""  # safetensors from `tactic train-selfcoll` ("" = the model shipped in tactic_deploy/assets)
    margin: float = 0.02  # m; the cost is (margin - predicted distance)_+^2 ...
    # ... and a configuration predicted in collision (distance < 0) counts as infeasible (x infeasible_factor)


@dataclass
class EEPoseCostConfig:
    w_position: float = 10.0  # lambda_ee position (the seed's "[1.5.0, 10.0]" read as (orientation, position))
    w_orientation: float = 1.5  # lambda_ee orientation
    sigma_p: float = 0.2  # m; position scale of Eq. 3
    sigma_R: float = 0.3  # orientation scale of Eq. 3 (on ‖I − R_gᵀ R‖_F; 15° of error ≈ 0.37)


@dataclass
class EffortCostConfig:
    weight: float = 1.0  # lambda_u; c_u = ‖u / action_std‖² / 7 (effort in per-joint std units)


@dataclass
class PostureCostConfig:
    weight: float = 1.0  # c = ‖q − q_ref‖² / 7 with q_ref the episode's start configuration (STORM's null-space
    # term; not in the seed): keeps the redundant arm from drifting into far-off postures on a short horizon


@dataclass
class ActiveForceCostConfig:
    weight: float = 1.0  # lambda_active (seed Eq. 8 is in N²)
    f_safe: float = 20.0  # N; the hinge of Eq. 8
    k_spr: float = 2000.0  # N/m; spring stiffness of Eq. 6 (`tactic fit-spring` fits it from a dataset)
    spring_file: str = ""  # JSON written by `tactic fit-spring`; when set, its k_spr replaces the value above
    delta_max: float = 0.02  # m; clip of the initial compression f / k_spr (Eq. 7)


@dataclass
class CostsConfig:
    """Rollout cost (seed E): J = Σ_i γ^i Σ_terms weight · c_term, infeasible terms x infeasible_factor."""

    gamma: float = 0.98  # discount over the horizon
    infeasible_factor: float = 1000.0  # multiplies a term at steps its feasibility check fails
    joint_limits: JointLimitCostConfig = field(default_factory=JointLimitCostConfig)
    self_collision: SelfCollisionCostConfig = field(default_factory=SelfCollisionCostConfig)
    ee_pose: EEPoseCostConfig = field(default_factory=EEPoseCostConfig)
    effort: EffortCostConfig = field(default_factory=EffortCostConfig)
    posture: PostureCostConfig = field(default_factory=PostureCostConfig)
    active_force: ActiveForceCostConfig = field(default_factory=ActiveForceCostConfig)
    # Sections of cost terms registered by other packages (the world model's goal / force / value terms):
    # name -> {weight: ..., <its parameters>}, e.g. `+mppi.costs.extra.goal_latent.weight=1.0`.
    extra: dict[str, Any] = field(default_factory=dict)


def _default_action_std() -> list[float]:
    return [0.25 * v for v in gen3.VELOCITY_LIMIT]


@dataclass
class MPPIConfig:
    """The MPPI planner (seed Table I)."""

    name: str = "default"  # option name
    n_particles: int = 100  # N sampled action sequences (the nominal sequence is one of them)
    horizon: int = 8  # H steps
    dt: float = 0.025  # s per step (the 40 Hz control period)
    temperature: float = 1.0  # lambda of the softmax weights w = softmax(-(J - min J) / lambda)
    execute: int = 2  # m actions executed per replan; the nominal sequence is shifted by m
    action_std: list[float] = field(default_factory=_default_action_std)  # rad/s; per-joint noise unit
    action_std_dataset: str = ""  # LeRobot dataset root whose meta/stats.json action std replaces action_std
    velocity_fraction: float = 1.0  # action limits = this x the joint velocity limits
    sampling: SamplingConfig = field(default_factory=SamplingConfig)  # contact-aware noise
    safety: SafetyConfig = field(default_factory=SafetyConfig)  # QP projection of the samples
    costs: CostsConfig = field(default_factory=CostsConfig)  # cost weights
    seed: int = 0  # noise generator seed
    dtype: str = "float32"  # torch dtype of the planner: float32 or float64
    device: str = "cpu"  # torch device
    threads: int = 1  # torch intra-op threads (0 = leave torch's default); 1 is fastest for these small
    # tensors and leaves the other core to the simulator / camera (more threads spin and contend under load)


@dataclass
class ControllerConfig:
    """Which implementations the planner composes (registries); the learned controller is another option."""

    name: str = "kinematic"  # controller option name
    rollout: str = "kinematic"  # rollout-model registry (tactic_deploy.rollout.ROLLOUTS)
    costs: list[str] = field(default_factory=lambda: ["joint_limits", "self_collision", "ee_pose", "effort", "posture",
                                                      "active_force"])  # cost-term registry names
    rescoring: str = "none"  # rescoring registry (the world model adds two-fidelity top-M rescoring)


register_schema("mppi_schema", MPPIConfig, group="mppi")
register_schema("controller_schema", ControllerConfig, group="controller")
