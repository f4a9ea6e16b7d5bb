"""`tactic fit-spring` on a LeRobot-layout dataset whose forces follow a known spring."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import torch

from tactic_data.dataset.features import STATE, TACTILE
from tactic_data.robot import N_TAXELS, BatchedKinematics
from tactic_deploy.spring import SpringFit

TACTIC = str(Path(sys.executable).parent / "tactic")


def _spring_dataset(root: Path, k_true: float, pad: int = 12) -> None:
    """Two episodes: the arm moves pad `pad` into a wall 5 mm away, then back; F = k * penetration."""
    kin = BatchedKinematics(dtype=torch.float64, limits="ignore")
    rows = {"episode_index": [], "frame_index": [], STATE: [], TACTILE: []}
    for ep in range(2):
        q = np.array([0.1 * ep, 0.5, 0.0, 1.6, 0.0, 0.8, 1.0])
        res = kin(torch.tensor(q), taxels=[pad])
        row = (res.taxel_normals[0] @ res.taxel_jacobians[0]).numpy()  # normal row of the pad
        step = row / (row @ row) * 0.001  # joint step moving the pad 1 mm along its normal
        wall = 0.005
        x = 0.0
        for t in range(40):
            x += 1.0 if t < 20 else -1.0
            qt = q + step * x
            xn = float((kin(torch.tensor(qt), taxels=[pad]).taxel_positions[0] - res.taxel_positions[0]) @ res.taxel_normals[0])
            f = np.zeros(N_TAXELS)
            f[pad] = 2.0 + k_true * max(0.0, xn - wall) if xn > wall else 0.0
            rows["episode_index"].append(ep)
            rows["frame_index"].append(t)
            rows[STATE].append(qt.astype(np.float32).tolist())
            rows[TACTILE].append(f.astype(np.float32).tolist())
    (root / "data" / "chunk-000").mkdir(parents=True)
    pq.write_table(pa.table(rows), root / "data" / "chunk-000" / "file-000.parquet")


def test_fit_spring_recovers_the_stiffness(tmp_path):
    _spring_dataset(tmp_path / "ds", k_true=1800.0)
    out = tmp_path / "spring.json"
    res = subprocess.run([TACTIC, "fit-spring", f"root={tmp_path / 'ds'}", f"out={out}", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    fit = SpringFit.load(out)
    assert abs(fit.k_spr - 1800.0) / 1800.0 < 0.05, fit
    assert fit.n_contacts == 2 and fit.r2 > 0.98
    assert json.loads(res.stdout.strip().splitlines()[-1])["k_spr"] == fit.k_spr


def test_fit_spring_names_a_missing_dataset(tmp_path):
    res = subprocess.run([TACTIC, "fit-spring", f"root={tmp_path / 'nothing'}", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "no parquet files" in res.stderr
