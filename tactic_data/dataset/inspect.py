"""``tactic dataset info`` and ``validate``: what a dataset holds, and whether training can rely on it."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from tactic_data.dataset import features as F
from tactic_data.dataset import sidecar


class DatasetError(RuntimeError):
    """A dataset that cannot be opened; the message names the root and the problem."""


def _info(root: Path) -> dict:
    path = root / "meta" / "info.json"
    if not path.is_file():
        raise DatasetError(f"{root}: not a LeRobot dataset (no meta/info.json)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: unreadable ({exc})") from None


def _episodes_table(root: Path):
    from lerobot.datasets.io_utils import load_episodes

    try:
        return load_episodes(root).to_pandas()
    except Exception as exc:  # noqa: BLE001 - any reader error means the same to the user
        raise DatasetError(f"{root}/meta/episodes: unreadable episode index ({type(exc).__name__}: {exc})") from None


def dataset_info(root: str | Path) -> dict:
    root = Path(root)
    info = _info(root)
    recs = sidecar.episodes(root, info.get("total_episodes"))
    tasks_path = root / "meta" / "tasks.parquet"
    tasks = []
    if tasks_path.is_file():
        import pandas as pd

        tasks = [str(t) for t in pd.read_parquet(tasks_path).index]
    size = sum(p.stat().st_size for p in root.rglob("*") if p.is_file())
    return {
        "root": str(root),
        "codebase_version": info.get("codebase_version"),
        "robot_type": info.get("robot_type"),
        "fps": info.get("fps"),
        "episodes": info.get("total_episodes"),
        "frames": info.get("total_frames"),
        "duration_s": round(info.get("total_frames", 0) / max(info.get("fps", 1), 1), 2),
        "tasks": tasks,
        "play": dict(Counter(r["play"] for r in recs)),
        "per_task": {t: dict(Counter(r["play"] for r in recs if r["task"] == t)) for t in sorted({r["task"] for r in recs})},
        "success": dict(Counter(str(r["success"]) for r in recs)),
        "features": {k: {"dtype": v["dtype"], "shape": list(v["shape"]),
                         **({"is_depth_map": True} if (v.get("info") or {}).get("is_depth_map") else {})}
                     for k, v in info["features"].items()},
        "bytes": size,
    }


def format_info(d: dict) -> str:
    lines = [f"dataset {d['root']}  (LeRobot {d['codebase_version']}, {d['robot_type']}, {d['fps']} Hz)",
             f"  episodes {d['episodes']}, frames {d['frames']} ({d['duration_s']} s), {d['bytes'] / 1e6:.1f} MB",
             f"  tasks: {', '.join(d['tasks']) or '-'}",
             f"  play: {d['play'] or '-'}   success: {d['success'] or '-'}"]
    for t, split in d["per_task"].items():
        lines.append(f"    {t}: {split}")
    lines.append("  features:")
    for k, v in d["features"].items():
        lines.append(f"    {k:<28} {v['dtype']:<8} {v['shape']}" + ("  depth (mm)" if v.get("is_depth_map") else ""))
    return "\n".join(lines)


def _video_frame_counts(path: Path) -> int:
    import av

    with av.open(str(path)) as c:
        return sum(1 for p in c.demux(c.streams.video[0]) if p.size > 0)


def validate(root: str | Path, decode_depth: bool = True, depth_range_mm: tuple[float, float] = (0.0, 10000.0)) -> list[str]:
    """Problems that would break training (empty list = valid)."""
    root = Path(root)
    problems: list[str] = []
    try:
        info = _info(root)
        eps = _episodes_table(root)
    except DatasetError as exc:
        return [str(exc)]
    fps = info["fps"]
    feats = info["features"]
    if fps != F.FPS:
        problems.append(f"fps is {fps}, expected {F.FPS}")
    want = None
    if F.RGB in feats:
        h, w = feats[F.RGB]["shape"][:2]
        want = F.dataset_features(w, h)
    for key in (want or {}):
        if key not in feats:
            problems.append(f"feature {key} missing")
            continue
        if list(feats[key]["shape"]) != list(want[key]["shape"]) or feats[key]["dtype"] != want[key]["dtype"]:
            problems.append(f"feature {key} is {feats[key]['dtype']} {feats[key]['shape']}, expected "
                            f"{want[key]['dtype']} {list(want[key]['shape'])}")
    if F.DEPTH in feats and not (feats[F.DEPTH].get("info") or {}).get("is_depth_map"):
        problems.append(f"{F.DEPTH} is not flagged is_depth_map (it would decode as a picture, not millimetres)")
    if len(eps) != info["total_episodes"]:
        problems.append(f"info.json says {info['total_episodes']} episodes, meta/episodes has {len(eps)}")
    problems += _check_rows(root, info, eps)
    problems += _check_videos(root, info, eps)
    if decode_depth and not problems:
        problems += _check_depth(root, info, depth_range_mm)
    recs = sidecar.episodes(root, info["total_episodes"])
    missing = sorted(set(range(info["total_episodes"])) - {r["episode_index"] for r in recs})
    if missing:
        problems.append(f"episodes {missing[:10]} have no record in meta/tactic/episodes.jsonl (task, expert/random)")
    for i in range(info["total_episodes"]):
        if not sidecar.sync_report_path(root, i).is_file():
            problems.append(f"episode {i} has no sync report ({sidecar.sync_report_path(root, i)})")
            break
    return problems


def _check_rows(root: Path, info: dict, eps) -> list[str]:
    import pyarrow.parquet as pq

    problems = []
    files = sorted((root / "data").glob("chunk-*/file-*.parquet"))
    if not files:
        return [f"{root}/data: no parquet data files"]
    tables = []
    for f in files:
        try:
            tables.append(pq.read_table(f).to_pandas())
        except Exception as exc:  # noqa: BLE001
            problems.append(f"{f}: unreadable parquet ({type(exc).__name__}: {exc})")
    if problems:
        return problems
    import pandas as pd

    df = pd.concat(tables, ignore_index=True).sort_values("index")
    if len(df) != info["total_frames"]:
        problems.append(f"data has {len(df)} rows, info.json says {info['total_frames']} frames")
    period = 1.0 / info["fps"]
    for e, g in df.groupby("episode_index"):
        n = len(g)
        row = eps[eps["episode_index"] == e]
        if row.empty:
            problems.append(f"episode {e}: rows in data but no entry in meta/episodes")
            continue
        if int(row["length"].iloc[0]) != n:
            problems.append(f"episode {e}: {n} rows but meta/episodes says length {int(row['length'].iloc[0])}")
        fi = g["frame_index"].to_numpy()
        if not np.array_equal(fi, np.arange(n)):
            problems.append(f"episode {e}: frame_index is not 0..{n - 1}")
        ts = g["timestamp"].to_numpy(np.float64)
        err = np.abs(ts - np.arange(n) * period)
        if err.max(initial=0) > 1e-4:
            problems.append(f"episode {e}: timestamps are off the {period * 1e3:.0f} ms grid by up to {err.max() * 1e3:.2f} ms")
    for key, ft in info["features"].items():
        if key not in F.VECTOR_KEYS or key not in df:
            continue
        arr = np.stack(df[key].to_numpy())
        if arr.shape[1:] != tuple(ft["shape"]):
            problems.append(f"{key}: rows of shape {arr.shape[1:]}, expected {tuple(ft['shape'])}")
        bad = ~np.isfinite(arr)
        if bad.any():
            rows = np.unique(np.nonzero(bad)[0])
            problems.append(f"{key}: NaN/inf in {len(rows)} rows (first index {int(df['index'].iloc[rows[0]])})")
    return problems


def _check_videos(root: Path, info: dict, eps) -> list[str]:
    problems = []
    for key, ft in info["features"].items():
        if ft["dtype"] != "video":
            continue
        col_c, col_f = f"videos/{key}/chunk_index", f"videos/{key}/file_index"
        if col_c not in eps:
            problems.append(f"{key}: meta/episodes has no video file index")
            continue
        for (c, fidx), g in eps.groupby([col_c, col_f]):
            path = root / info["video_path"].format(video_key=key, chunk_index=int(c), file_index=int(fidx))
            if not path.is_file():
                problems.append(f"{key}: missing video {path}")
                continue
            try:
                n = _video_frame_counts(path)
            except Exception as exc:  # noqa: BLE001
                problems.append(f"{path}: unreadable video ({type(exc).__name__}: {exc})")
                continue
            rows = int(g["length"].sum())
            if n != rows:
                problems.append(f"{path}: {n} video frames for {rows} rows of episodes {list(g['episode_index'])}")
    return problems


def _check_depth(root: Path, info: dict, depth_range_mm: tuple[float, float]) -> list[str]:
    """Decode the first and last depth frame of every episode and check they are millimetres in range."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(root.name, root=root)
    problems = []
    lo, hi = depth_range_mm
    for e in range(info["total_episodes"]):
        a, b = int(ds.meta.episodes[e]["dataset_from_index"]), int(ds.meta.episodes[e]["dataset_to_index"]) - 1
        for idx in (a, b):
            d = ds[idx][F.DEPTH].numpy()
            if d.size and (np.nanmax(d) > hi or np.nanmin(d) < lo or not np.isfinite(d).all()):
                problems.append(f"episode {e} frame {idx}: depth outside [{lo}, {hi}] mm "
                                f"(min {np.nanmin(d):.1f}, max {np.nanmax(d):.1f})")
    return problems
