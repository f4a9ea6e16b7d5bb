"""Validation of joint configurations shared by every kinematics implementation."""

from __future__ import annotations

from typing import Literal

import torch

from tactic_data.robot import gen3

LimitMode = Literal["raise", "clamp", "ignore"]
LIMIT_MODES = ("raise", "clamp", "ignore")
_TOL = 1e-9


def check_configurations(q: torch.Tensor, limits: LimitMode = "raise") -> torch.Tensor:
    """Validate ``q`` of shape ``(..., 7)`` and apply the limit policy.

    - shape other than ``(..., 7)``: ``ValueError``;
    - NaN or inf anywhere: ``ValueError`` (always, whatever ``limits`` says);
    - beyond the hard limits of joints 2, 4, 6 (continuous joints have none):
      ``"raise"`` → ``ValueError`` naming the joint, ``"clamp"`` → clamped to the limit (documented
      behaviour for callers that want it), ``"ignore"`` → evaluated as given (planners that price limit
      violations in their cost).
    """
    if limits not in LIMIT_MODES:
        raise ValueError(f"limits must be one of {LIMIT_MODES}, got {limits!r}")
    if q.ndim < 1 or q.shape[-1] != gen3.N_JOINTS:
        raise ValueError(f"joint configuration must have shape (..., {gen3.N_JOINTS}), got {tuple(q.shape)}")
    if not q.is_floating_point():
        raise ValueError(f"joint configuration must be floating point, got {q.dtype}")
    finite = torch.isfinite(q)
    if not bool(finite.all()):
        bad = sorted({int(j) for j in torch.nonzero(~finite)[:, -1].tolist()})
        raise ValueError(f"joint configuration contains NaN/inf in {[gen3.JOINT_NAMES[j] for j in bad]}")
    if limits == "ignore":
        return q
    upper = torch.tensor(gen3.HARD_POSITION_LIMIT, dtype=q.dtype, device=q.device)
    if limits == "clamp":
        return torch.clamp(q, -upper, upper)
    over = q.abs() > upper + _TOL
    if bool(over.any()):
        j = int(torch.nonzero(over)[0, -1])
        value = float(q.reshape(-1, gen3.N_JOINTS)[over.reshape(-1, gen3.N_JOINTS).any(-1)][0, j])
        raise ValueError(
            f"{gen3.JOINT_NAMES[j]} = {value:.4f} rad is beyond its limit ±{gen3.HARD_POSITION_LIMIT[j]} rad "
            "(pass limits='clamp' to clamp or limits='ignore' to evaluate anyway)"
        )
    return q
