"""Learned self-collision distance of the Gen3 (STORM's recipe): `tactic train-selfcoll`.

Labels: for random configurations, the minimum signed distance (m, negative when penetrating) between
the robot's collision capsules (:func:`tactic_data.robot.gen3.capsules`) over every pair of links that
are not neighbours in the chain and do not already touch at q = 0, computed with ``coal``. Model: an MLP
on (sin q, cos q) with hidden layers [256, 64], ReLU, dropout 0.1, trained by regression on the distance
clipped to ``label_clip`` (far-apart links do not matter). Checkpoint: ``<out>.safetensors`` (weights) and
``<out>.json`` (architecture, pairs, metrics, config) — never pickle.
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from tactic_data.stage import hydra_stage

log = logging.getLogger(__name__)
FORMAT = "tactic-selfcoll-v1"
#: The model shipped with the controller (trained by `tactic train-selfcoll out=<this>`).
DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[1] / "tactic_deploy" / "assets" / "selfcoll_gen3"


# ---- labels ------------------------------------------------------------------------------------------
def _capsule_geometry():
    from tactic_data.robot import gen3

    caps = gen3.capsules()
    links = [gen3.LINK_NAMES.index(c.link) for c in caps]
    return caps, links


def collision_pairs() -> list[tuple[int, int]]:
    """Capsule index pairs that are checked: not chain neighbours, and apart at q = 0."""
    caps, links = _capsule_geometry()
    zero = capsule_distances(np.zeros((1, 7)), [(i, j) for i in range(len(caps)) for j in range(i + 1, len(caps))])
    pairs = []
    for k, (i, j) in enumerate((i, j) for i in range(len(caps)) for j in range(i + 1, len(caps))):
        if abs(links[i] - links[j]) >= 2 and zero[0, k] > 0.0:
            pairs.append((i, j))
    return pairs


def capsule_distances(q: np.ndarray, pairs: list[tuple[int, int]], progress: bool = False) -> np.ndarray:
    """Signed distances (B, P) between capsule pairs at configurations q (B, 7), with coal."""
    import coal
    from tqdm import tqdm

    from tactic_data.robot import BatchedKinematics

    caps, links = _capsule_geometry()
    with torch.inference_mode():
        R, p = BatchedKinematics(dtype=torch.float64, limits="ignore").link_frames(torch.as_tensor(q, dtype=torch.float64))
    R, p = R.numpy(), p.numpy()
    shapes, local = [], []
    for c in caps:
        axis = c.b - c.a
        length = float(np.linalg.norm(axis))
        z = axis / length
        x = np.cross(z, [1.0, 0, 0]) if abs(z[0]) < 0.9 else np.cross(z, [0, 1.0, 0])
        x /= np.linalg.norm(x)
        shapes.append(coal.Capsule(c.radius, length))
        local.append((np.column_stack([x, np.cross(z, x), z]), 0.5 * (c.a + c.b)))
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    out = np.empty((len(q), len(pairs)))
    for b in tqdm(range(len(q)), desc="coal distances", disable=not progress, mininterval=1.0):
        tf = []
        for c, (Rl, pl) in enumerate(local):
            Rw, pw = R[b, links[c]], p[b, links[c]]
            tf.append(coal.Transform3s(Rw @ Rl, Rw @ pl + pw))
        for k, (i, j) in enumerate(pairs):
            res.clear()
            out[b, k] = coal.distance(shapes[i], tf[i], shapes[j], tf[j], req, res)
    return out


def sample_configurations(n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform within the hard limits (continuous joints over one turn: the features are periodic)."""
    from tactic_data.robot import gen3

    hi = np.array([np.pi if c else lim for c, lim in zip(gen3.CONTINUOUS, gen3.HARD_POSITION_LIMIT)])
    return rng.uniform(-hi, hi, size=(n, gen3.N_JOINTS))


# ---- model -------------------------------------------------------------------------------------------
class SelfCollisionNet(nn.Module):
    """(..., 7) joint positions -> (...,) predicted minimum capsule distance in metres."""

    def __init__(self, hidden: list[int] | tuple[int, ...] = (256, 64), dropout: float = 0.1,
                 output_scale: float = 0.1):
        super().__init__()
        layers, width = [], 14
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU(), nn.Dropout(dropout)]
            width = h
        layers.append(nn.Linear(width, 1))
        self.net = nn.Sequential(*layers)
        self.hidden, self.dropout, self.output_scale = list(hidden), float(dropout), float(output_scale)

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        x = torch.cat([torch.sin(q), torch.cos(q)], dim=-1)  # (..., 14)
        return self.net(x).squeeze(-1) * self.output_scale  # (...,)

    def distance(self, q: torch.Tensor) -> torch.Tensor:
        return self(q)


def save_selfcoll(model: SelfCollisionNet, out: str | Path, meta: dict) -> tuple[Path, Path]:
    from safetensors.torch import save_file

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    weights, info = out.with_suffix(".safetensors"), out.with_suffix(".json")
    save_file({k: v.detach().cpu().float().contiguous() for k, v in model.state_dict().items()}, str(weights))
    info.write_text(json.dumps({"format": FORMAT, "hidden": model.hidden, "dropout": model.dropout,
                                "output_scale": model.output_scale, "input": "sin(q), cos(q)", **meta}, indent=2))
    return weights, info


def load_selfcoll(path: str | Path | None = None) -> SelfCollisionNet:
    """Load a checkpoint written by :func:`save_selfcoll` (``path`` with or without suffix)."""
    from safetensors.torch import load_file

    base = Path(path) if path else DEFAULT_CHECKPOINT
    base = base.with_suffix("") if base.suffix in (".safetensors", ".json") else base
    weights, info = base.with_suffix(".safetensors"), base.with_suffix(".json")
    if not weights.is_file() or not info.is_file():
        raise FileNotFoundError(f"self-collision checkpoint {weights} / {info} not found (run `tactic train-selfcoll`)")
    meta = json.loads(info.read_text())
    if meta.get("format") != FORMAT:
        raise ValueError(f"{info}: not a {FORMAT} checkpoint (format {meta.get('format')!r})")
    model = SelfCollisionNet(meta["hidden"], meta["dropout"], meta["output_scale"])
    model.load_state_dict(load_file(str(weights)))
    return model.eval()


# ---- stage -------------------------------------------------------------------------------------------
@dataclass
class TrainSelfCollConfig:
    samples: int = 20000  # labelled configurations (STORM: 10k+)
    val_fraction: float = 0.1  # held out for the reported metrics
    hidden: list[int] = field(default_factory=lambda: [256, 64])  # MLP hidden widths
    dropout: float = 0.1  # dropout after each hidden layer
    label_clip: float = 0.15  # m; distances are clipped to [-label_clip, label_clip] for the regression
    collision_weight: float = 5.0  # loss weight of samples in collision or within `near` of it (rare, and what matters)
    near: float = 0.01  # m; see collision_weight
    margin: float = 0.02  # m; the deploy cost's margin, for the reported recall at that margin
    epochs: int = 80  # passes over the training set
    batch_size: int = 256  # samples per step
    lr: float = 1e-3  # AdamW learning rate
    weight_decay: float = 1e-4  # AdamW weight decay
    seed: int = 0  # sampling and initialisation seed
    threads: int = 2  # torch intra-op threads
    out: str = "outputs/selfcoll/selfcoll_gen3"  # checkpoint path without suffix (.safetensors + .json)


def train(cfg: TrainSelfCollConfig) -> tuple[SelfCollisionNet, dict]:
    from tqdm import tqdm

    if cfg.samples < 100 or not 0 < cfg.val_fraction < 1:
        raise ValueError("samples must be >= 100 and 0 < val_fraction < 1")
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    pairs = collision_pairs()
    q = sample_configurations(cfg.samples, rng)
    d = capsule_distances(q, pairs, progress=True).min(axis=1)
    y = np.clip(d, -cfg.label_clip, cfg.label_clip)
    n_val = max(1, int(cfg.val_fraction * cfg.samples))
    qt, yt = torch.tensor(q, dtype=torch.float32), torch.tensor(y, dtype=torch.float32)
    wt = torch.where(yt < cfg.near, cfg.collision_weight, 1.0)
    q_tr, y_tr, w_tr, q_va, y_va = qt[n_val:], yt[n_val:], wt[n_val:], qt[:n_val], yt[:n_val]
    model = SelfCollisionNet(cfg.hidden, cfg.dropout)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs)
    bar = tqdm(range(cfg.epochs), desc="train self-collision", mininterval=1.0)
    for _ in bar:
        model.train()
        perm = torch.randperm(len(q_tr))
        for i in range(0, len(perm), cfg.batch_size):
            idx = perm[i:i + cfg.batch_size]
            loss = (w_tr[idx] * (model(q_tr[idx]) - y_tr[idx]).square()).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        sched.step()
        bar.set_postfix(loss=f"{loss.item():.2e}")
    model.eval()
    with torch.no_grad():
        pred = model(q_va)
    d_va = torch.tensor(d[:n_val], dtype=torch.float32)
    coll, pred_coll = d_va < 0, pred < 0
    metrics = {
        "val_mae_m": float((pred - y_va).abs().mean()),
        "val_sign_accuracy": float((coll == pred_coll).float().mean()),
        "val_collision_recall": float((pred_coll & coll).sum() / coll.sum().clamp_min(1)),
        "val_collision_recall_at_margin": float(((pred < cfg.margin) & coll).sum() / coll.sum().clamp_min(1)),
        "val_false_alarm_at_margin": float(((pred < cfg.margin) & (d_va > cfg.margin)).sum() / (d_va > cfg.margin).sum().clamp_min(1)),
        "val_collision_fraction": float(coll.float().mean()),
        "samples": cfg.samples,
        "pairs": [list(p) for p in pairs],
    }
    return model, metrics


@hydra_stage("train-selfcoll", TrainSelfCollConfig, config_name="train_selfcoll")
def run(cfg: TrainSelfCollConfig) -> dict:
    model, metrics = train(cfg)
    weights, info = save_selfcoll(model, cfg.out, {"metrics": metrics, "config": asdict(cfg)})
    log.info("self-collision model: %s", {k: v for k, v in metrics.items() if k != "pairs"})
    print(json.dumps({"checkpoint": str(weights), **{k: v for k, v in metrics.items() if k != "pairs"}}))
    return metrics


main = run
