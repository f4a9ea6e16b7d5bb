"""`tactic sim` (expert episode -> .rrd, success count over seeds) and `tactic bench sim` (one JSON line)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tactic_data.robot import TAXEL_NAMES

TACTIC = str(Path(sys.executable).with_name("tactic"))


def _tactic(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([TACTIC, *args], capture_output=True, text=True, timeout=600, cwd=cwd)


def _json_lines(stdout: str) -> list[dict]:
    return [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]


def test_tactic_sim_runs_an_expert_maze_episode_and_writes_an_rrd(tmp_path):
    from rerun.chunk import RrdReader

    rrd = tmp_path / "maze.rrd"
    out = _tactic("sim", "task=maze", f"rrd={rrd}", "render_every=4", f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    episode, summary = _json_lines(out.stdout)
    assert episode["task"] == "maze" and episode["policy"] == "expert" and episode["success"] is True
    assert summary == {"task": "maze", "policy": "expert", "episodes": 1, "successes": 1, "seeds": [0, 0],
                       "seeds_failed": []}
    paths = set(RrdReader(rrd).store().schema().entity_paths())
    assert {"/camera/rgb", "/camera/depth", "/camera/segmentation", f"/skin/{TAXEL_NAMES[0]}",
            f"/skin/{TAXEL_NAMES[21]}", "/progress/goal_distance_m", "/joints/q/1"} <= paths, sorted(paths)
    assert any(p.startswith("/world/robot") for p in paths), sorted(paths)


def test_tactic_sim_counts_successes_over_seeds(tmp_path):
    out = _tactic("sim", "task=limb_repositioning", "policy=random", "episodes=2", "seed=5", "rrd=",
                  "task.episode_seconds=1.0", f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    *episodes, summary = _json_lines(out.stdout)
    assert [e["seed"] for e in episodes] == [5, 6] and all(e["seconds"] == 1.0 for e in episodes)
    assert summary["episodes"] == 2 and summary["successes"] == sum(e["success"] for e in episodes)
    assert not list(tmp_path.glob("*.rrd"))


def test_tactic_sim_refuses_bad_input(tmp_path):
    out = _tactic("sim", "policy=greedy", "rrd=", f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert out.returncode != 0 and "policy must be one of" in out.stderr
    out = _tactic("sim", "task=nope", "rrd=", f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert out.returncode != 0 and "nope" in out.stderr


def test_bench_sim_prints_one_json_line(tmp_path):
    out = _tactic("bench", "sim", "task=side_rollover", "physics_seconds=1", "frames=3", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    (figures,) = _json_lines(out.stdout)
    assert figures["bench"] == "sim" and figures["physics_rtf"] > 0 and figures["rtf_with_expert"] > 0
    assert figures["physics_cores"] == 1 and figures["task"] == "side_rollover"
    for res in ("320x240", "640x480"):
        for kind in ("rgbd", "rgbd_seg"):
            assert figures[f"render_{res}_{kind}_p50_ms"] > 0
