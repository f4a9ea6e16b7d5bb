"""A kill -9 during `tactic build` leaves earlier episodes intact and loadable; a re-run completes the dataset."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tactic_data.dataset.inspect import validate


@pytest.mark.slow
def test_kill_9_during_build_keeps_committed_episodes_and_rerun_resumes(tmp_path, raw_sessions, kill_9_when):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    raw, root = tmp_path / "raw", tmp_path / "ds"
    raw_sessions(raw, 4, seconds=3.0)
    cmd = [sys.executable, "-m", "tactic_data.cli", "build", f"raw={raw}", f"root={root}", "repo_id=test/crash",
           "progress=false"]
    info = root / "meta" / "info.json"

    def one_committed() -> bool:
        try:
            return json.loads(info.read_text())["total_episodes"] >= 1
        except (OSError, ValueError, KeyError):
            return False

    kill_9_when(cmd, one_committed, settle_s=0.5,  # well into the next episode
                ended="build finished before it could be killed; make the sessions longer")
    committed = json.loads(info.read_text())["total_episodes"]
    assert 1 <= committed < 4
    ds = LeRobotDataset("test/crash", root=root)
    assert ds.meta.total_episodes == committed
    ds[len(ds) - 1]  # the last committed frame decodes
    assert validate(root, decode_depth=False) == []
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert f"{committed} already built" in rerun.stdout
    ds = LeRobotDataset("test/crash", root=root)
    assert ds.meta.total_episodes == 4
    assert validate(root) == []


def test_bench_build_prints_both_presets_and_their_ratio_as_json():
    import json

    out = subprocess.run([sys.executable, "-m", "tactic_data.cli", "bench", "build", "episodes=1", "seconds=2"], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-4000:]
    fig = json.loads(out.stdout.strip().splitlines()[-1])
    assert fig["bench"] == "build" and fig["width"] == 320 and fig["height"] == 240 and fig["cores"] <= 2
    for preset in ("lerobot", "fast"):
        assert fig[f"{preset}_realtime_factor"] > 0 and fig[f"{preset}_frames_per_s"] > 0
    assert fig["fast_over_lerobot"] == pytest.approx(fig["fast_realtime_factor"] / fig["lerobot_realtime_factor"],
                                                     rel=0.02)
