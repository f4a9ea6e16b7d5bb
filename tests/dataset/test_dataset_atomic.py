"""A build killed while LeRobot writes a parquet file leaves the dataset loadable (no footer-less file)."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pyarrow as pa
import pyarrow.parquet as pq

KILLED_WRITER = """
import os, signal, sys
import pyarrow as pa
from lerobot.datasets import dataset_writer
from tactic_data.dataset.atomic import atomic_parquet_files
with atomic_parquet_files():
    w = dataset_writer.pq.ParquetWriter(sys.argv[1], pa.schema([("x", pa.float32())]))
    w.write_table(pa.table({"x": pa.array([1.0, 2.0], pa.float32())}))
    os.kill(os.getpid(), signal.SIGKILL)  # killed before the footer is written
"""


def test_parquet_appears_only_complete_and_a_killed_write_leaves_only_a_partial_file(tmp_path):
    from lerobot.datasets import dataset_writer

    from tactic_data.dataset.atomic import atomic_parquet_files

    path = tmp_path / "file-000.parquet"
    with atomic_parquet_files():
        w = dataset_writer.pq.ParquetWriter(path, pa.schema([("x", pa.float32())]))
        w.write_table(pa.table({"x": pa.array([1.0], pa.float32())}))
        assert not path.exists()  # nothing a loader would read while it is being written
        w.close()
    assert pq.read_table(path)["x"].to_pylist() == [1.0]
    assert dataset_writer.pq is pq  # restored

    killed = tmp_path / "file-001.parquet"
    subprocess.run([sys.executable, "-c", KILLED_WRITER, str(killed)], timeout=120)
    assert not killed.exists() and (tmp_path / "file-001.parquet.partial").exists()


def test_dataset_with_a_partial_file_loads_and_the_next_build_removes_it(built, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from tactic_data.dataset.atomic import remove_partial_files

    _, root, _ = built
    copy = tmp_path / "ds"
    shutil.copytree(root, copy)
    data = next((copy / "data").glob("**/*.parquet"))
    partial = data.with_name("file-099.parquet.partial")
    partial.write_bytes(data.read_bytes()[: len(data.read_bytes()) // 2])  # a write cut short
    ds = LeRobotDataset("test/synthetic", root=copy)
    assert ds.meta.total_episodes == 2
    ds[len(ds) - 1]
    assert remove_partial_files(copy) == [partial] and not partial.exists()
