"""Contact-aware action sampling (seed C-A, C-B; DESIGN.md §7).

With J̃ = diag(ρ) Jⁿ over the active pads, G_force = J̃ᵀ (J̃ J̃ᵀ + εI)⁻¹ J̃ (Cholesky) projects onto the
contact-normal directions and G_null = I − G_force onto the motions that leave every contact's normal
distance unchanged. Noise per horizon step, in per-joint action-std units s:

    δu = σ_force G_force (s ⊙ ξ₁) + σ_null G_null (s ⊙ ξ₂) + σ_min s ⊙ ξ₃.

With no contact G_force = 0 and G_null = I. The nominal (zero-noise) sequence is always particle 0.
"""

from __future__ import annotations

import torch

from tactic_deploy.config import SamplingConfig
from tactic_deploy.contacts import ContactState
from tactic_deploy.registry import Registry

SAMPLERS: Registry["Sampler"] = Registry("sampler")


def contact_operators(rows: torch.Tensor, rho: torch.Tensor, eps: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(G_force, G_null), each (7, 7), from normal rows (K, 7) and weights ρ (K,)."""
    n = rows.shape[-1]
    eye = torch.eye(n, dtype=rows.dtype, device=rows.device)
    if rows.shape[0] == 0:
        return torch.zeros_like(eye), eye
    J = rho[:, None] * rows  # (K, 7)
    L = torch.linalg.cholesky(J @ J.T + eps * torch.eye(J.shape[0], dtype=J.dtype, device=J.device))
    G_force = J.T @ torch.cholesky_solve(J, L)  # (7, 7)
    return G_force, eye - G_force


class Sampler:
    """Draws ``(N, H, 7)`` action sequences around a nominal ``(H, 7)``; particle 0 is the nominal."""

    def __init__(self, cfg: SamplingConfig, action_std: torch.Tensor):
        self.cfg = cfg
        self.action_std = action_std  # (7,)

    def noise_operators(self, contacts: ContactState) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(A_force, A_null, A_min): δu = A_force ξ₁ + A_null ξ₂ + A_min ξ₃, each (7, 7)."""
        raise NotImplementedError

    def sample(self, nominal: torch.Tensor, n: int, contacts: ContactState, generator: torch.Generator
               ) -> torch.Tensor:
        H, dof = nominal.shape
        A_f, A_n, A_m = self.noise_operators(contacts)
        W = torch.cat([A_f, A_n, A_m], dim=1).T  # (21, 7): δu = [ξ₁ ξ₂ ξ₃] @ W
        xi = torch.randn(n, H, 3 * dof, generator=generator, dtype=nominal.dtype, device=nominal.device)
        xi[0] = 0.0  # the nominal sequence is one of the particles
        return nominal + xi @ W  # (N, H, 7)


@SAMPLERS.register("contact_aware")
class ContactAwareSampler(Sampler):
    def noise_operators(self, contacts: ContactState):
        c, s = self.cfg, torch.diag(self.action_std)
        G_force, G_null = contact_operators(contacts.normal_rows, contacts.rho, c.eps)
        return c.sigma_force * G_force @ s, c.sigma_null * G_null @ s, c.sigma_min * s


@SAMPLERS.register("gaussian")
class GaussianSampler(Sampler):
    """Plain MPPI noise (no contact shaping): σ_null s ⊙ ξ, a baseline."""

    def noise_operators(self, contacts: ContactState):
        s = torch.diag(self.action_std)
        zero = torch.zeros_like(s)
        return zero, self.cfg.sigma_null * s, zero
