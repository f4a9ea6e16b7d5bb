"""The contact geometry of one planning step: which pads touch, how hard, and their normal Jacobian rows.

Sign convention (DESIGN.md §7): n_k is the pad's OUTWARD normal in the world frame, so the normal row
Jⁿ_k = n_kᵀ J_k gives v_k = Jⁿ_k q̇ > 0 when the pad moves into the object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from tactic_data.robot import N_TAXELS, BatchedKinematics, Kinematics


@dataclass
class ContactState:
    """Everything the sampler, the safety projection and the force cost need about the current contacts."""

    q: torch.Tensor  # (7,) measured joint positions
    forces: torch.Tensor  # (22,) measured pad forces, N
    active: torch.Tensor  # (K_t,) int64 pad indices with f >= f_min (K_t)
    rho: torch.Tensor  # (K_t,) min(1, f / f_sat)
    normal_rows: torch.Tensor  # (K_t, 7) n_kᵀ J_k at q for the active pads
    safe: torch.Tensor  # (K_s,) positions INTO `active` of the pads with f >= f_safe (the K_max largest)

    @property
    def n_active(self) -> int:
        return int(self.active.numel())

    @property
    def active_forces(self) -> torch.Tensor:
        return self.forces[self.active]


def contact_state(q: torch.Tensor, forces: torch.Tensor, kinematics: BatchedKinematics | Kinematics, f_min: float,
                  f_sat: float, f_safe: float, k_max: int) -> ContactState:
    """Active set, ρ and normal rows from one measurement (q (7,), forces (22,)); ``kinematics`` is the
    torch BatchedKinematics or the Pinocchio Kinematics (the same model, cheaper for one configuration)."""
    if forces.shape != (N_TAXELS,):
        raise ValueError(f"pad forces must have shape ({N_TAXELS},), got {tuple(forces.shape)}")
    if not bool(torch.isfinite(forces).all()):
        raise ValueError("pad forces contain NaN/inf (a missing sensor reading)")
    active = torch.nonzero(forces >= f_min).flatten()
    f_active = forces[active]
    rho = (f_active / f_sat).clamp(max=1.0)
    if active.numel() and isinstance(kinematics, Kinematics):  # one configuration: Pinocchio is ~4x cheaper
        kin = kinematics.compute(q.detach().double().cpu().numpy())
        idx = active.cpu().numpy()
        rows = torch.as_tensor(np.einsum("ki,kij->kj", kin.taxel_normals[idx], kin.taxel_jacobians[idx]),
                               dtype=q.dtype, device=q.device)  # (K_t, 7)
    elif active.numel():
        kin = kinematics(q, taxels=active)
        rows = (kin.taxel_normals.unsqueeze(-2) @ kin.taxel_jacobians).squeeze(-2)  # (K_t, 7)
    else:
        rows = torch.zeros(0, q.shape[-1], dtype=q.dtype, device=q.device)
    over = torch.nonzero(f_active >= f_safe).flatten()
    if over.numel() > k_max:  # keep the K_max largest forces
        over = over[torch.argsort(f_active[over], descending=True)[:k_max]]
    return ContactState(q=q, forces=forces, active=active, rho=rho, normal_rows=rows, safe=over)
