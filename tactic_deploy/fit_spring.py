"""Fit the spring stiffness k_spr of the active force cost from a dataset: `tactic fit-spring root=<dataset>`.

For every episode and pad, each contact (force at or above ``f_min`` for at least ``min_samples`` frames)
is followed from its onset: the normal displacement Δxⁿ = n_kᵀ J_k Δq from the measured joint positions
(BatchedKinematics) accumulates into a compression δ with the planner's own rule (seed Eq. 5), and
k_spr is the least-squares slope of F − F_onset = k δ over all contacts. Reads the LeRobot v3 parquet
files (``data/**/*.parquet``, features ``observation.state`` and ``observation.tactile``).
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from tactic_data.stage import hydra_stage
from tactic_deploy.spring import contact_segments, fit_stiffness, propagate_compression

log = logging.getLogger(__name__)


@dataclass
class FitSpringConfig:
    root: str = "datasets/tactic_sim"  # LeRobot dataset root (folder with meta/ and data/)
    f_min: float = 2.0  # N; contact onset threshold
    min_samples: int = 4  # frames a contact must last to be used
    max_force: float = 60.0  # N; frames above this are left out (saturated / not a spring any more)
    out: str = "outputs/spring/spring.json"  # where the fit is written (mppi.costs.active_force.spring_file)


def load_frames(root: str | Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """episode index -> (q (T, 7), forces (T, 22)) ordered by frame index."""
    import pyarrow.parquet as pq

    from tactic_data.dataset.features import STATE, TACTILE

    files = sorted(Path(root).glob("data/**/*.parquet"))
    if not files:
        raise FileNotFoundError(f"no parquet files under {Path(root) / 'data'} (is {root} a LeRobot dataset?)")
    episodes: dict[int, list] = {}
    for f in files:
        table = pq.read_table(f, columns=["episode_index", "frame_index", STATE, TACTILE]).to_pydict()
        for e, i, q, t in zip(table["episode_index"], table["frame_index"], table[STATE], table[TACTILE]):
            episodes.setdefault(int(e), []).append((int(i), q, t))
    out = {}
    for e, rows in episodes.items():
        rows.sort(key=lambda r: r[0])
        out[e] = (np.asarray([r[1] for r in rows], dtype=float), np.asarray([r[2] for r in rows], dtype=float))
    return out


def contact_samples(q: np.ndarray, forces: np.ndarray, cfg: FitSpringConfig) -> tuple[list, list]:
    """(force rises, compressions) of every contact of one episode."""
    from tactic_data.robot import BatchedKinematics

    kin = BatchedKinematics(dtype=torch.float64, limits="ignore")
    with torch.inference_mode():
        res = kin(torch.as_tensor(q))
        rows = (res.taxel_normals.unsqueeze(-2) @ res.taxel_jacobians).squeeze(-2).numpy()  # (T, 22, 7)
    dq = np.diff(q, axis=0)  # (T-1, 7)
    dxn = np.einsum("tkj,tj->tk", rows[:-1], dq)  # (T-1, 22): frame t-1 -> t
    rises, comps = [], []
    for k in range(forces.shape[1]):
        for a, b in contact_segments(forces[:, k], cfg.f_min, cfg.min_samples):
            seg = slice(a + 1, b)  # displacements after the onset frame a
            delta = propagate_compression(torch.zeros(1, dtype=torch.float64),
                                          torch.as_tensor(dxn[a:b - 1, k:k + 1])).numpy()[:, 0]
            rise = forces[seg, k] - forces[a, k]
            keep = forces[seg, k] <= cfg.max_force
            if keep.sum():
                rises.append(rise[keep])
                comps.append(delta[keep])
    return rises, comps


@hydra_stage("fit-spring", FitSpringConfig, config_name="fit_spring")
def run(cfg: FitSpringConfig) -> int:
    from tqdm import tqdm

    episodes = load_frames(cfg.root)
    rises, comps = [], []
    for e in tqdm(sorted(episodes), desc="contacts per episode"):
        r, c = contact_samples(*episodes[e], cfg)
        rises += r
        comps += c
    fit = fit_stiffness(rises, comps, cfg.f_min, dataset=str(cfg.root))
    fit.save(cfg.out)
    log.info("spring fit: %s", fit)
    print(json.dumps({"out": cfg.out, **asdict(fit)}))
    return 0


main = run
