"""A small synthetic dataset built once for the dataset tests (no simulator needed)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tactic_data.raw import EpisodeInfo
from tactic_data.raw.synthetic import SyntheticStreams, write_synthetic_session


def make_raw(directory: Path, n: int = 2, seconds: float = 3.0, start: int = 0) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    out = []
    for i in range(start, start + n):
        p = directory / f"episode_{i:06d}.mcap"
        write_synthetic_session(p, SyntheticStreams(seconds=seconds, seed=i),
                                EpisodeInfo(task="3d_maze", play="expert" if i % 2 == 0 else "random",
                                            operator="synthetic", seed=i))
        out.append(p)
    return out


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """(raw dir, dataset root, BuildSummary) of two good sessions, one with a camera gap, one cut short."""
    from tactic_data.dataset.build import BuildConfig, build

    base = tmp_path_factory.mktemp("built")
    raw = base / "raw"
    make_raw(raw, 2)
    write_synthetic_session(raw / "episode_000002.mcap",
                            SyntheticStreams(seconds=2.0, drop_camera_after_s=1.0, gap_ms=300.0, seed=2))
    good = (raw / "episode_000001.mcap").read_bytes()
    (raw / "episode_000003.mcap").write_bytes(good[: int(len(good) * 0.6)])
    root = base / "ds"
    summary = build(BuildConfig(raw=str(raw), repo_id="test/synthetic", root=str(root), progress=False))
    return raw, root, summary


@pytest.fixture()
def dataset_copy(built, tmp_path):
    _, root, _ = built
    dst = tmp_path / "copy"
    shutil.copytree(root, dst)
    return dst


@pytest.fixture()
def raw_sessions():
    """The session writer helper, for tests that add sessions of their own."""
    return make_raw
