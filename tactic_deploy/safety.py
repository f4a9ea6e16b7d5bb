"""Safety projection QP (seed C-C): keep every sampled action out of the contacts that are already too hard.

For constraint rows ``A`` (K, 7) and bounds ``b`` (K,) (the caller builds ``A_k = n_kᵀ J_k`` and
``b_k = −v_sep`` for the pads in K_safe), each action ``u`` becomes

    u_proj = argmin ‖x − u‖²  s.t.  A x ≤ b.

Because K ≤ 6 the QP is solved exactly by enumeration: for every one of the 2^K active sets S the
equality-constrained least squares ``A_S x = b_S`` has the closed form

    λ_S = (A_S A_Sᵀ + εI)⁻¹ (A_S u − b_S),   x_S = u − A_Sᵀ λ_S,

and the feasible candidate of least objective is the optimum (the optimum is one of the candidates, and
every feasible candidate costs at least as much). Every candidate's λ, objective and residual is linear
(or quadratic) in s = A u − b, so the 2^K Cholesky solves depend only on (A, b) and are done once per
planning step; all N × H actions then go through two small matrix products covering every active set
(see :class:`SafetyProjector`). With a ridge ε > 0 an active row is met only up to ε·λ_k. If no active
set is feasible (contradictory rows), the least-violation candidate is returned, flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

MAX_CONSTRAINTS = 6  # 2^6 = 64 active sets; beyond that the enumeration is not what you want
_BIG = 1e30  # objective penalty of an infeasible candidate (finite in float32, far above any objective)


@dataclass
class ProjectionInfo:
    """What the projection did, per action (shapes are the batch shape of ``u``)."""

    active_set: torch.Tensor  # (...,) int64 bitmask of the active constraints of the chosen candidate
    infeasible: torch.Tensor  # (...,) bool: no active set was feasible, the least-violation one was used
    moved: torch.Tensor  # (...,) bool: the action was changed (some constraint was violated)
    max_violation: torch.Tensor  # (...,) largest (A u_proj − b)_+ after projection
    n_constraints: int  # K

    @property
    def any_infeasible(self) -> bool:
        return bool(self.infeasible.any())


class SafetyProjector:
    """The projection for fixed (A, b): precomputes the 2^K active-set solutions once, then ``project(u)``.

    A planner builds one per planning step (the rows are shared by all N × H actions).

    Everything per candidate is a function of the residual s = A u − b (K numbers per action), so the
    per-action work is two small matrix products over all active sets at once:
    λ_S = H_S s with H_S = (A_S A_Sᵀ + εI)⁻¹ on the active rows (0 elsewhere); the objective
    ‖x_S − u‖² = ‖A_Sᵀ λ_S‖² = sᵀ Q_S s with Q_S = H_Sᵀ (A Aᵀ) H_S; the inactive rows' residual
    (A x_S − b)_inactive = R_S s with R_S = (I − A Aᵀ H_S) restricted to inactive rows (the active rows
    hold by construction, up to the ridge's ε λ). Only the chosen set's step x − u = −Aᵀ λ is formed.
    Active sets whose rows are linearly dependent are skipped: an independent subset spans the same face.
    """

    def __init__(self, A: torch.Tensor, b: torch.Tensor, eps: float = 1e-4, tol: float | None = None):
        if A.ndim not in (2, 3) or A.shape[-1] != 7:
            raise ValueError(f"constraint rows A must have shape (K, 7) (or (P, K, 7) for P problems), "
                             f"got {tuple(A.shape)}")
        if b.shape != A.shape[:-1]:
            raise ValueError(f"bounds b must have shape {tuple(A.shape[:-1])} to match A, got {tuple(b.shape)}")
        if A.shape[-2] > MAX_CONSTRAINTS:
            raise ValueError(f"at most {MAX_CONSTRAINTS} constraints (2^K active sets), got K={A.shape[-2]}; "
                             "keep the K_max largest forces")
        if eps < 0:
            raise ValueError(f"ridge eps must be >= 0, got {eps}")
        if not (torch.isfinite(A).all() and torch.isfinite(b).all()):
            raise ValueError("constraint rows A / bounds b contain NaN or inf")
        self.batched = A.ndim == 3
        A = A if self.batched else A[None]  # (P, K, 7)
        b = (b if self.batched else b[None]).to(A.dtype)  # (P, K)
        self.A, self.b, self.eps = A, b, float(eps)
        self.K = K = A.shape[-2]
        if K == 0:
            self.tol = 0.0
            return
        dtype, dev = A.dtype, A.device
        if tol is None:  # rounding of the closed-form solutions, relative to the problem's scale
            scale = 1.0 + A.abs().amax((-1, -2)) ** 2 + b.abs().amax(-1)  # (P,)
            tol = (1e-10 if dtype == torch.float64 else 2e-5) * scale
        self.tol = torch.as_tensor(tol, dtype=dtype, device=dev).reshape(-1, 1, 1)  # (P or 1, 1, 1)
        n_sets = 1 << K
        bits = torch.arange(n_sets, device=dev)
        mask = ((bits[:, None] >> torch.arange(K, device=dev)) & 1).to(dtype)  # (S, K) active rows
        gram = (A @ A.transpose(-1, -2))[:, None]  # (P, 1, K, K)
        eye = torch.eye(K, dtype=dtype, device=dev)
        # Inactive rows/cols become identity so every system is K x K and SPD; their λ comes out 0.
        masked_gram = mask[:, :, None] * gram * mask[:, None, :]  # (P, S, K, K)
        diag_scale = gram.diagonal(dim1=-2, dim2=-1).amax(-1, keepdim=True).clamp_min(torch.finfo(dtype).tiny)
        cond = torch.linalg.eigvalsh(masked_gram + torch.diag_embed(diag_scale * (1 - mask)))[..., 0]  # (P, S)
        self.usable = cond > (1e-9 if dtype == torch.float64 else 1e-6) * diag_scale[..., 0]  # (P, S) independent rows
        G = masked_gram + torch.diag_embed(self.eps * mask + (1 - mask))
        H = torch.cholesky_solve(torch.diag_embed(mask).expand_as(G), torch.linalg.cholesky(G))  # λ = H s
        GH = gram @ H  # (P, S, K, K)
        Q = H.transpose(-1, -2) @ GH  # (P, S, K, K): objective = sᵀ Q s
        P = A.shape[0]
        self._H = H.reshape(P * n_sets, K, K)
        self._Q = Q.reshape(P, n_sets, K * K).transpose(1, 2).contiguous()  # (P, K*K, S)
        R_full = eye - GH  # (P, S, K, K): residual of every row
        R = (1 - mask)[:, :, None] * R_full  # inactive rows only (active rows hold up to the ridge)
        # Laid out (P, K_in, K_row * S) so a product gives (M, K_row, S): the max over the rows then runs
        # over a strided axis with the 2^K sets contiguous (vectorised), not over a length-K inner axis.
        self._R = R.permute(0, 3, 2, 1).reshape(P, K, K * n_sets).contiguous()
        self._R_full = R_full.permute(0, 3, 2, 1).reshape(P, K, K * n_sets).contiguous()
        self._penalty = torch.where(self.usable, 0.0, float("inf")).to(dtype)[:, None, :]  # (P, 1, S)
        self._n_sets = n_sets

    def project(self, u: torch.Tensor) -> tuple[torch.Tensor, ProjectionInfo]:
        if u.shape[-1] != 7:
            raise ValueError(f"actions u must have shape (..., 7), got {tuple(u.shape)}")
        P = self.A.shape[0]
        if self.batched and (u.ndim < 2 or u.shape[0] != P):
            raise ValueError(f"with {P} constraint sets, u must have shape ({P}, ..., 7), got {tuple(u.shape)}")
        batch = u.shape[:-1]
        K, S = self.K, self._n_sets if self.K else 1
        if K == 0:
            zeros = torch.zeros(batch, dtype=torch.int64, device=u.device)
            false = torch.zeros(batch, dtype=torch.bool, device=u.device)
            return u.clone(), ProjectionInfo(zeros, false, false.clone(), torch.zeros(batch, dtype=u.dtype), 0)
        flat = u.reshape(P, -1, 7).to(self.A.dtype)  # (P, M, 7)
        M = flat.shape[1]
        At = self.A.transpose(-1, -2)  # (P, 7, K)
        s = torch.baddbmm(-self.b[:, None, :], flat, At)  # (P, M, K) residual of the unprojected action
        ss = (s[..., :, None] * s[..., None, :]).view(P, M, K * K)
        objective = torch.baddbmm(self._penalty, ss, self._Q)  # (P, M, S); unusable sets: inf
        worst = torch.bmm(s, self._R).view(P, M, K, S).amax(-2)  # (P, M, S) largest inactive-row residual
        # Infeasible candidates get +BIG (float arithmetic: masked_fill / where on bool masks are several
        # times slower here); BIG is far above any objective, so the minimum is the feasible minimum.
        objective += (worst - self.tol).clamp_min(0).sign_().mul_(_BIG)
        value, best = objective.min(-1)  # (P, M)
        infeasible = value >= _BIG  # (P, M): no usable active set is feasible
        if bool(infeasible.any()):  # rare: contradictory rows. Least violation of ALL rows instead.
            resid = torch.bmm(s, self._R_full).view(P, M, K, S).clamp_min(0).amax(-2) + self._penalty
            best = torch.where(infeasible, resid.argmin(-1), best)
        offset = (torch.arange(P, device=u.device) * S)[:, None]
        lam = torch.bmm(self._H[(best + offset).view(-1)], s.reshape(P * M, K, 1)).view(P, M, K)
        u_proj = flat - torch.bmm(lam, self.A)  # x = u − Aᵀ λ
        violation = torch.baddbmm(-self.b[:, None, :], u_proj, At).clamp_min(0).amax(-1)
        info = ProjectionInfo(
            active_set=best.view(batch),
            infeasible=infeasible.view(batch),
            moved=(best != 0).view(batch),
            max_violation=violation.view(batch).to(u.dtype),
            n_constraints=K,
        )
        return u_proj.view(*batch, 7).to(u.dtype), info


def project_actions(u: torch.Tensor, A: torch.Tensor, b: torch.Tensor, eps: float = 1e-4
                    ) -> tuple[torch.Tensor, ProjectionInfo]:
    """Project actions ``u`` (..., 7) onto {x : A x ≤ b} (A (K, 7), b (K,), K ≤ 6) in the Euclidean norm.

    Returns ``(u_proj, info)``; see :class:`ProjectionInfo`. ``eps`` is the ridge on A_S A_Sᵀ (the seed's
    ε); pass a tiny value for an exact projection. ``A`` and ``b`` are cast to ``u``'s dtype.
    ``A`` (P, K, 7), ``b`` (P, K) with ``u`` (P, ..., 7) solves P independent problems in one call.
    """
    A = torch.as_tensor(A, dtype=u.dtype, device=u.device)
    b = torch.as_tensor(b, dtype=u.dtype, device=u.device)
    return SafetyProjector(A, b, eps=eps).project(u)
