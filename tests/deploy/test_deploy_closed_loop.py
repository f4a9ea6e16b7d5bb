"""Closed loop in the simulator: `tactic deploy` reaches free-path maze goals, writes .rrd + JSON; the ablation."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tactic_data.sim import MazeTaskConfig
from tactic_deploy.ablation import AblationConfig, run_ablation
from tactic_deploy.config import ControllerConfig, MPPIConfig
from tactic_deploy.deploy import DeployConfig, run_episodes
from tactic_deploy.injection import ContactInjectionTaskConfig

TACTIC = str(Path(sys.executable).parent / "tactic")
FREE_PATH = {"wall_height": [0.03, 0.05]}  # the wall (and the pillars) stay below the straight path


def _maze(seconds: float) -> MazeTaskConfig:
    return MazeTaskConfig(episode_seconds=seconds, **FREE_PATH)


@pytest.mark.slow
def test_kinematic_controller_reaches_free_path_maze_goals(tmp_path):
    cfg = DeployConfig(mppi=MPPIConfig(), controller=ControllerConfig(), task=_maze(20.0),
                       episodes=4, seed=0,
                       rrd=str(tmp_path / "d.rrd"), summary=str(tmp_path / "d.json"))
    s = run_episodes(cfg, progress=False)
    assert s["success_rate"] == 1.0, [(e["final_position_error_m"], e["final_angle_error_rad"]) for e in s["per_episode"]]
    for e in s["per_episode"]:
        assert e["max_commanded_velocity_ratio"] <= 1.0 + 1e-9 and not e["holds"]
    assert json.loads((tmp_path / "d.json").read_text())["episodes"] == 4
    assert (tmp_path / "d.rrd").stat().st_size > 10_000


def test_deploy_cli_runs_the_maze_and_writes_rrd_and_summary(tmp_path):
    rrd, summary = tmp_path / "maze.rrd", tmp_path / "maze.json"
    res = subprocess.run([TACTIC, "deploy", "controller=kinematic", "task=maze", "task.episode_seconds=1.0",
                          "task.wall_height=[0.03,0.05]", f"rrd={rrd}", f"summary={summary}",
                          f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    s = json.loads(summary.read_text())
    ep = s["per_episode"][0]
    assert s["controller"] == "kinematic" and s["task"] == "maze" and ep["control_steps"] == 40
    for key in ("success", "violations", "max_force_n", "planning_latency_ms"):
        assert key in ep
    assert set(ep["planning_latency_ms"]) == {"p50", "p90", "p99"}
    assert rrd.stat().st_size > 1000
    # The goal got closer in one second.
    assert ep["final_position_error_m"] < 0.4


def test_deploy_cli_rejects_a_wrong_type_and_an_unknown_mode(tmp_path):
    res = subprocess.run([TACTIC, "deploy", "episodes=two"], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "episodes" in res.stderr
    res = subprocess.run([TACTIC, "deploy", "mode=sometimes", "task.episode_seconds=0.1", "rrd=", "summary=",
                          f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "lockstep or realtime" in res.stderr
    # A demo / CI run can demand success: 0.1 s cannot reach the goal, so the exit status says so.
    res = subprocess.run([TACTIC, "deploy", "task.episode_seconds=0.1", "min_success_rate=1.0", "rrd=", "summary=",
                          f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 1 and "min_success_rate" in res.stderr


def test_realtime_mode_holds_on_a_missed_deadline(tmp_path):
    cfg = DeployConfig(mppi=MPPIConfig(), controller=ControllerConfig(), task=_maze(0.5), mode="realtime",
                       deadline_ms=1e-3, rrd="", summary="")
    s = run_episodes(cfg, progress=False)
    ep = s["per_episode"][0]
    assert ep["missed_deadlines"] >= 1 and ep["missed_deadlines"] == ep["holds"]["missed deadline"]
    # Every plan was late, so the arm never moved: the tool stays where it started.
    assert ep["max_commanded_velocity_ratio"] == 0.0


def test_ablation_runs_both_arms_and_reports_mean_and_std(tmp_path):
    task = ContactInjectionTaskConfig(episode_seconds=2.0)
    s = run_ablation(AblationConfig(mppi=MPPIConfig(), controller=ControllerConfig(), task=task, seeds=2,
                                    out=str(tmp_path / "a.json")), progress=False)
    assert set(s["table"]) == {"contact_aware", "contact_aware_qp"}
    for row in s["table"].values():
        assert len(row["violations"]) == 2 and row["violations_std"] >= 0
        assert 2.0 < row["max_force_mean_n"] < 150.0  # the plates did press, with bounded (spring-driven) force
    assert json.loads((tmp_path / "a.json").read_text())["seeds"] == 2


@pytest.mark.slow
def test_qp_projection_reduces_violations_over_ten_seeds():
    s = run_ablation(AblationConfig(mppi=MPPIConfig(), controller=ControllerConfig(), seeds=10, out=""),
                     progress=False)
    without, with_qp = s["table"]["contact_aware"], s["table"]["contact_aware_qp"]
    assert with_qp["violations_mean"] < without["violations_mean"], (without, with_qp)


class _DroppedPad:
    """The simulator, except that pad 5 reads NaN (a dropped skin board) from the 4th control step on."""

    def __init__(self, env):
        self._env, self._k = env, 0

    def __getattr__(self, name):
        return getattr(self._env, name)

    def reset(self, **kw):
        self._k = 0
        return self._env.reset(**kw)

    def step(self, action):
        self.commands.append(np.asarray(action, dtype=float))
        obs, r, term, trunc, info = self._env.step(action)
        self._k += 1
        if self._k >= 4:
            obs = dict(obs, tactile=np.asarray(obs["tactile"], dtype=float).copy())
            obs["tactile"][5] = np.nan
        return obs, r, term, trunc, info


def test_a_missing_pad_reading_in_closed_loop_holds_and_is_reported():
    from tactic_data.sim import TacticEnv

    cfg = DeployConfig(mppi=MPPIConfig(), controller=ControllerConfig(), task=_maze(0.5), rrd="", summary="")
    env = _DroppedPad(TacticEnv(_maze(0.5)))
    env.__dict__["commands"] = []
    s = run_episodes(cfg, env=env, progress=False)
    ep = s["per_episode"][0]
    assert any("force reading" in reason for reason in ep["holds"]), ep["holds"]
    assert sum(ep["holds"].values()) >= 7  # every replan after the dropout held
    moved = [float(np.abs(c).max()) for c in env.commands]
    assert max(moved[:4]) > 0 and max(moved[4:]) == 0.0  # it moved before, then sent zero velocity only


def test_lockstep_is_reproducible_and_an_episode_replays_alone():
    def run(episodes: int, seed: int) -> list[dict]:
        cfg = DeployConfig(mppi=MPPIConfig(), controller=ControllerConfig(), task=_maze(0.5), episodes=episodes,
                           seed=seed, rrd="", summary="")
        return run_episodes(cfg, progress=False)["per_episode"]

    def outcome(e: dict) -> tuple:
        return e["seed"], e["final_position_error_m"], e["final_angle_error_rad"], e["max_commanded_velocity_ratio"]

    batch = run(2, 0)
    assert [outcome(e) for e in batch] == [outcome(e) for e in run(2, 0)]  # same config, same run
    assert outcome(run(1, 1)[0]) == outcome(batch[1])  # episode 1 alone = episode 1 after episode 0
