"""What the builder keeps beside the LeRobot files, under ``<root>/meta/tactic/`` (travels with push/pull):

- ``episodes.jsonl``: one line per dataset episode: raw file, task, play, success, operator, notes,
  camera K (at dataset resolution), extrinsics, grid start t0_ns.
- ``sync/episode_NNNNNN.json``: the episode's sync report (per-stream rate, drops, largest gap, jitter).
- ``refused.jsonl``: raw files the last builds refused, with the reasons.
- ``build.json``: topic map, sync rules and encoder of the build.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

SIDECAR = Path("meta") / "tactic"


def sidecar_dir(root: str | Path) -> Path:
    return Path(root) / SIDECAR


def _append_line(path: Path, record: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as f:
        f.write(json.dumps(record, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())


def write_json(path: Path, obj) -> None:
    """Atomic JSON write (temp file + rename), so a crash never leaves half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=True))
    os.replace(tmp, path)


def read_jsonl(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if line:
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:  # a torn last line of a killed build
                continue
    return out


def episodes(root: str | Path, committed: int | None = None) -> list[dict]:
    """Episode records; with ``committed`` (the dataset's total_episodes) only those the dataset holds."""
    recs = read_jsonl(sidecar_dir(root) / "episodes.jsonl")
    if committed is not None:
        recs = [r for r in recs if r["episode_index"] < committed]
    by_index = {r["episode_index"]: r for r in recs}  # a re-built index (after a crash) wins
    return [by_index[i] for i in sorted(by_index)]


def add_episode(root: str | Path, record: dict) -> None:
    _append_line(sidecar_dir(root) / "episodes.jsonl", record)


def add_refusal(root: str | Path, record: dict) -> None:
    _append_line(sidecar_dir(root) / "refused.jsonl", record)


def sync_report_path(root: str | Path, episode_index: int) -> Path:
    return sidecar_dir(root) / "sync" / f"episode_{episode_index:06d}.json"
