"""`tactic` as users run it: a subprocess, with Hydra overrides, including wrong keys and types."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

TACTIC = [sys.executable, "-m", "tactic_data.cli"]


def tactic(*args, cwd=None):
    return subprocess.run([*TACTIC, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_help_lists_every_stage_with_one_line():
    out = tactic("--help")
    assert out.returncode == 0
    for stage in ("record", "build", "label", "train-wm", "train-iql", "deploy", "demo", "dataset", "bench",
                  "robot-info"):
        line = next((ln for ln in out.stdout.splitlines() if ln.strip().startswith(stage + " ")), None)
        assert line is not None and len(line.split()) > 1, stage


def test_no_arguments_prints_help_and_fails():
    out = tactic()
    assert out.returncode == 2 and "usage: tactic" in out.stdout


def test_unknown_stage_is_named():
    out = tactic("trian-wm")
    assert out.returncode == 2
    assert "unknown stage 'trian-wm'" in out.stderr


def test_a_stage_that_is_not_built_says_so_and_exits_nonzero():
    from tactic_data.cli import PLANNED, _entry_points

    planned = sorted(set(PLANNED) - set(_entry_points("tactic.stages")))
    if not planned:
        pytest.skip("every stage is built")
    out = tactic(planned[0], "episodes=1")
    assert out.returncode == 3
    assert "not built yet" in out.stderr and "Traceback" not in out.stderr


def test_robot_info_writes_a_rerun_recording_at_a_configuration(tmp_path):
    rrd = tmp_path / "arm.rrd"
    out = tactic("robot-info", f"rrd={rrd}", "q=[0,0.5,0,1.0,0,0.5,0]", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "joint_7" in out.stdout and "upper_arm" in out.stdout
    assert rrd.stat().st_size > 1000
    assert rrd.read_bytes()[:4] == b"RRF2"


def test_mistyped_key_fails_at_start_naming_the_key(tmp_path):
    out = tactic("robot-info", "rdd=x.rrd", cwd=tmp_path)
    assert out.returncode != 0
    assert "rdd" in out.stderr
    assert not (tmp_path / "x.rrd").exists()


def test_wrong_type_fails_at_start_naming_the_key(tmp_path):
    out = tactic("bench", "kinematics", "batch=lots", cwd=tmp_path)
    assert out.returncode != 0
    assert "batch" in out.stderr and "lots" in out.stderr
    assert out.stdout.strip() == ""


def test_stage_help_shows_its_config():
    out = tactic("robot-info", "--help")
    assert out.returncode == 0
    assert "rrd" in out.stdout and "q:" in out.stdout


def test_bench_kinematics_prints_one_json_line(tmp_path):
    out = tactic("bench", "kinematics", "batch=32", "repeats=5", "pinocchio_repeats=1", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    figures = json.loads(lines[0])
    assert figures["batch"] == 32 and figures["batched_p50_ms"] > 0 and figures["pinocchio_loop_median_ms"] > 0
    assert not list(Path(tmp_path).iterdir())  # a benchmark leaves no output folders behind


def test_unknown_benchmark_is_named():
    out = tactic("bench", "warp-drive")
    assert out.returncode == 2 and "unknown benchmark 'warp-drive'" in out.stderr


def test_stage_entry_function_accepts_a_ready_config(tmp_path):
    from tactic_data.robot.info import RobotInfoConfig, run

    assert run.run(RobotInfoConfig(rrd=str(tmp_path / "r.rrd"))) == 0
    assert (tmp_path / "r.rrd").exists()
