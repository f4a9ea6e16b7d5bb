"""`tactic dataset info|validate|viz` and what an inconsistent dataset reports."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from tactic_data.dataset import features as F
from tactic_data.dataset.inspect import dataset_info, validate

TACTIC = [sys.executable, "-m", "tactic_data.cli"]


def _tactic(*args, timeout=300):
    return subprocess.run([*TACTIC, *args], capture_output=True, text=True, timeout=timeout)


def test_info_lists_episodes_frames_features_tasks_and_expert_random_split(built):
    _, root, summary = built
    out = _tactic("dataset", "info", f"root={root}", "json=true")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["episodes"] == 2 and d["frames"] == summary.frames and d["fps"] == 40
    assert d["tasks"] == ["3d_maze"] and d["play"] == {"expert": 1, "random": 1}
    assert d["features"][F.DEPTH]["is_depth_map"] is True and d["features"][F.TACTILE]["shape"] == [22]
    text = _tactic("dataset", "info", f"root={root}").stdout
    assert "episodes 2" in text and "expert" in text


def test_validate_accepts_the_built_dataset(built):
    _, root, _ = built
    out = _tactic("dataset", "validate", f"root={root}")
    assert out.returncode == 0 and "valid" in out.stdout, out.stderr


def test_validate_names_each_inconsistency_and_exits_non_zero(dataset_copy):
    root = dataset_copy
    data = sorted((root / "data").glob("chunk-*/file-*.parquet"))[0]
    t = pq.read_table(data)
    state = np.stack(t.column(F.STATE).to_numpy(zero_copy_only=False)).astype(np.float32)
    state[3, 2] = np.nan
    ts = t.column("timestamp").to_numpy().copy()
    ts[5] += 0.004
    t = t.set_column(t.schema.get_field_index(F.STATE), F.STATE, pa.array(list(state), type=t.schema.field(F.STATE).type))
    t = t.set_column(t.schema.get_field_index("timestamp"), "timestamp", pa.array(ts, type=pa.float32()))
    pq.write_table(t, data)
    video = sorted((root / "videos" / F.DEPTH).glob("chunk-*/file-*.mp4"))[-1]
    video.unlink()
    problems = validate(root)
    text = "\n".join(problems)
    assert "NaN" in text and F.STATE in text
    assert "timestamps are off the 25 ms grid" in text
    assert f"missing video {video}" in text
    out = _tactic("dataset", "validate", f"root={root}")
    assert out.returncode == 1 and "INVALID" in out.stderr and "NaN" in out.stderr


def test_validate_counts_video_frames_against_rows(dataset_copy):
    root = dataset_copy
    info = json.loads((root / "meta" / "info.json").read_text())
    info["total_frames"] += 3
    (root / "meta" / "info.json").write_text(json.dumps(info))
    assert any("rows, info.json says" in p for p in validate(root, decode_depth=False))


def test_not_a_dataset_is_a_clear_error(tmp_path):
    assert validate(tmp_path) == [f"{tmp_path}: not a LeRobot dataset (no meta/info.json)"]
    out = _tactic("dataset", "info", f"root={tmp_path}")
    assert out.returncode != 0 and "not a LeRobot dataset" in out.stderr
    assert _tactic("dataset", "frobnicate").returncode == 2


def test_viz_writes_an_rrd_with_images_depth_forces_joints_and_actions(built, tmp_path):
    from rerun.chunk import RrdReader

    _, root, _ = built
    rrd = tmp_path / "ep1.rrd"
    out = _tactic("dataset", "viz", f"root={root}", "episode=1", "every=10", f"rrd={rrd}", "progress=false")
    assert out.returncode == 0, out.stderr[-2000:]
    schema = RrdReader(rrd).store().schema()
    paths = set(schema.entity_paths())
    assert {"/camera/rgb", "/camera/depth", "/joints/q/joint_1", "/action/joint_7", "/tactile/bars"} <= paths
    assert any(p.startswith("/world/robot") for p in paths)
    assert {str(c) for c in schema.index_columns()} >= {"Index(timeline:frame)", "Index(timeline:time)"}
    assert dataset_info(root)["episodes"] == 2
