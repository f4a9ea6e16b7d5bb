"""Resuming a LeRobot dataset without rebuilding its episode index through ``datasets``' parquet builder.

The build commits every episode on its own (``save_episode`` then ``finalize``; the next episode
``LeRobotDataset.resume``-s), so that a kill -9 cannot touch the episodes before it. Each resume loads the
episode index, ``meta/episodes/*/*.parquet`` less its ``stats/*`` columns, with LeRobot's ``load_episodes``:
``datasets.Dataset.from_parquet`` runs its builder over every file and derives the features of all ~140
columns, ~0.2 s for a handful of episodes and growing with their number, which made resuming a sixth of the
build's time. While :func:`lean_episode_index` is active the same table (same rows, columns, order and
features; a test compares them) is read with pyarrow, only the columns kept, and wrapped as an in-memory
``datasets.Dataset``: ~0.04 s. Files whose columns differ fall back to LeRobot's loader.
"""

from __future__ import annotations

import logging
from contextlib import contextmanager
from pathlib import Path

log = logging.getLogger(__name__)


def load_episode_index(root: Path):
    """LeRobot's ``load_episodes(root)`` (the episode index without per-episode stats), read with pyarrow."""
    import datasets
    import pyarrow as pa
    import pyarrow.parquet as pq
    from lerobot.datasets.io_utils import load_episodes
    from lerobot.datasets.utils import EPISODES_DIR

    paths = sorted((Path(root) / EPISODES_DIR).glob("*/*.parquet"))
    if not paths:
        return load_episodes(root)  # LeRobot's own error for a dataset without an index
    names, columns, tables = None, None, []
    for path in paths:
        with pq.ParquetFile(path) as f:  # one footer read per file: its columns, then its rows
            have = f.schema_arrow.names
            if names is None:
                names, columns = have, [n for n in have if not n.startswith("stats/")]
            elif set(have) != set(names):
                log.debug("%s: columns differ from %s; loading the episode index with LeRobot", path, paths[0])
                return load_episodes(root)
            tables.append(f.read(columns=columns))
    return datasets.Dataset(pa.concat_tables(tables))


@contextmanager
def lean_episode_index():
    """While active, LeRobot's metadata loads its episode index with :func:`load_episode_index`."""
    from lerobot.datasets import dataset_metadata

    base = dataset_metadata.load_episodes
    dataset_metadata.load_episodes = load_episode_index
    try:
        yield
    finally:
        dataset_metadata.load_episodes = base
