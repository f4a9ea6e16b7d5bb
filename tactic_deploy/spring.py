"""The linear spring contact model of the active force cost (seed Eq. 4–8) and its offline fit.

Compression along the pad's outward normal accumulates as δ_i = max(0, δ_{i-1} + Δxⁿ_i) with
Δxⁿ_i = Jⁿ_k Δq_i > 0 into the object (DESIGN.md §7 sign), starting from δ_0 = clip(f_k / k_spr, 0, δ_max)
(Eq. 7); the predicted force is F̂ = k_spr δ (Eq. 6).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch


def propagate_compression(delta0: torch.Tensor, dx: torch.Tensor) -> torch.Tensor:
    """δ_1..δ_H for every particle at once: ``delta0`` (K,), ``dx`` (..., H, K) -> (..., H, K).

    The recursion δ_i = max(0, δ_{i-1} + x_i) is a reflected random walk (Lindley's recursion), whose
    closed form is δ_i = S_i + max(δ_0, −min_{j≤i} S_j) with S_i = Σ_{j≤i} x_j: a cumsum and a cummin
    instead of a Python loop over the horizon.
    """
    S = torch.cumsum(dx, dim=-2)
    low = torch.cummin(S, dim=-2).values
    return S + torch.maximum(delta0, -low)


@dataclass
class SpringFit:
    """What `tactic fit-spring` writes (JSON): the stiffness and how well it explains the data."""

    k_spr: float  # N/m
    n_samples: int  # contact samples used
    n_contacts: int  # contact episodes (onset to release) used
    rmse: float  # N, residual of F - F_onset ≈ k δ
    r2: float  # coefficient of determination
    f_min: float  # N, contact-onset threshold used
    dataset: str = ""  # where the data came from

    def save(self, path: str | Path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(asdict(self), indent=2))

    @classmethod
    def load(cls, path: str | Path) -> "SpringFit":
        data = json.loads(Path(path).read_text())
        if "k_spr" not in data or not np.isfinite(data["k_spr"]) or data["k_spr"] <= 0:
            raise ValueError(f"{path}: not a spring fit (needs a positive k_spr)")
        return cls(**data)


def contact_segments(forces: np.ndarray, f_min: float, min_len: int = 3) -> list[tuple[int, int]]:
    """[start, end) index ranges where ``forces`` (T,) stays at or above ``f_min`` for >= min_len samples."""
    on = forces >= f_min
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_len]


def fit_stiffness(force_rises: list[np.ndarray], compressions: list[np.ndarray], f_min: float,
                  dataset: str = "") -> SpringFit:
    """Least squares through the origin of F − F_onset = k δ over every contact segment."""
    if not force_rises:
        raise ValueError("no contact segments to fit the spring on (no pad reached f_min long enough)")
    f = np.concatenate(force_rises)
    d = np.concatenate(compressions)
    keep = d > 1e-6  # only samples where the kinematics says the pad is pushed in
    if keep.sum() < 5:
        raise ValueError(f"only {int(keep.sum())} samples with positive compression: cannot fit k_spr")
    f, d = f[keep], d[keep]
    k = float((d @ f) / (d @ d))
    resid = f - k * d
    ss_tot = float(((f - f.mean()) ** 2).sum())
    return SpringFit(k_spr=k, n_samples=int(f.size), n_contacts=len(force_rises), rmse=float(np.sqrt((resid**2).mean())),
                     r2=1.0 - float((resid**2).sum()) / max(ss_tot, 1e-12), f_min=f_min, dataset=dataset)
