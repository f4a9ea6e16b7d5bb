"""The learned self-collision model: the shipped one agrees with coal, and `tactic train-selfcoll` works."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import torch

from tactic_deploy.config import ControllerConfig, MPPIConfig
from tactic_deploy.mppi import MPPI
from tactic_train.selfcoll import (TrainSelfCollConfig, capsule_distances, collision_pairs, load_selfcoll,
                                   sample_configurations, train)

TACTIC = str(Path(sys.executable).parent / "tactic")


def test_shipped_model_agrees_with_coal_on_fresh_configurations():
    rng = np.random.default_rng(12345)  # not the training seed
    q = sample_configurations(3000, rng)
    d = capsule_distances(q, collision_pairs()).min(axis=1)
    with torch.no_grad():
        pred = load_selfcoll().distance(torch.tensor(q, dtype=torch.float32)).numpy()
    coll = d < 0
    assert coll.sum() > 30  # the sampler does produce collisions
    assert ((pred < 0) == coll).mean() > 0.95
    assert (pred[coll] < 0.02).mean() > 0.95  # at the cost's margin (2 cm) nearly every collision is priced
    assert np.abs(pred - np.clip(d, -0.15, 0.15)).mean() < 0.006


def test_cost_term_flags_a_folded_arm_as_infeasible():
    rng = np.random.default_rng(7)
    q = sample_configurations(4000, rng)
    d = capsule_distances(q, collision_pairs()).min(axis=1)
    bad, good = q[np.argmin(d)], q[np.argmax(d)]
    p = MPPI(MPPIConfig(), ControllerConfig(costs=["self_collision"]))
    ctx = p.observe(np.zeros(7), np.zeros(22), None)
    term = p.terms[0]
    rollout = p.roll_out(ctx, torch.zeros(2, 8, 7, dtype=p.dtype))
    rollout.q[0], rollout.q[1] = p._t(bad), p._t(good)
    tc = term.evaluate(rollout, ctx)
    assert tc.infeasible[0].all() and not tc.infeasible[1].any()
    assert float(tc.per_step[1].max()) == 0.0


def test_train_selfcoll_writes_a_loadable_safetensors_checkpoint(tmp_path):
    out = tmp_path / "sc"
    res = subprocess.run([TACTIC, "train-selfcoll", "samples=400", "epochs=2", f"out={out}",
                          f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    line = json.loads(res.stdout.strip().splitlines()[-1])
    assert Path(line["checkpoint"]).suffix == ".safetensors"
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["hidden"] == [256, 64] and meta["dropout"] == 0.1 and "metrics" in meta
    model = load_selfcoll(out)
    assert model(torch.zeros(5, 7)).shape == (5,)


def test_train_selfcoll_rejects_a_wrong_type():
    res = subprocess.run([TACTIC, "train-selfcoll", "samples=many"], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "samples" in res.stderr


def test_train_in_process_reports_metrics():
    model, metrics = train(TrainSelfCollConfig(samples=300, epochs=1, threads=1))
    assert 0.0 <= metrics["val_sign_accuracy"] <= 1.0 and len(metrics["pairs"]) == 21
