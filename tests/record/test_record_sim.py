"""`tactic record` in simulation: the teleoperation loop through the emulated exoskeleton and UDP skin,
one raw MCAP per episode, trigger start/stop, scene reset, metadata, build, crash safety, MCAP replay."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tactic_data.dataset import features as F
from tactic_data.dataset import sidecar
from tactic_data.raw import read_session, recover

TACTIC = [sys.executable, "-m", "tactic_data.cli"]
# Tests never assert timing: the gap bounds are loosened so a loaded CI machine cannot refuse episodes.
LOOSE = [f"build.sync.streams.{s}.max_gap_ms=2000" for s in ("rgb", "depth", "joints", "tactile", "exo", "action")]


def _record(tmp: Path, *overrides: str, timeout=900) -> subprocess.CompletedProcess:
    cmd = [*TACTIC, "record", f"raw={tmp / 'raw'}", "repo_id=test/rec", f"build.root={tmp / 'ds'}",
           f"hydra.run.dir={tmp / 'hydra'}", "progress=false", *LOOSE, *overrides]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rec")
    out = _record(tmp, "task=maze", "episodes=2", "episode_seconds=2.5")
    assert out.returncode == 0, out.stderr[-4000:]
    return tmp, out


@pytest.mark.slow
def test_record_writes_one_mcap_per_episode_with_every_stream_and_metadata(recorded):
    tmp, out = recorded
    files = sorted((tmp / "raw").glob("episode_*.mcap"))
    assert [f.name for f in files] == ["episode_000000.mcap", "episode_000001.mcap"]
    plays = []
    for f in files:
        s = read_session(f)
        assert s.complete
        assert s.episode.task == "maze" and s.episode.operator == "simulated" and isinstance(s.episode.success, bool)
        plays.append(s.episode.play)
        assert set(s.streams) == {"rgb", "depth", "joints", "tactile", "exo", "action"}
        assert s.K is not None and s.extrinsics is not None
        rgb, depth = s.stream("rgb").frame(0), s.stream("depth").frame(0)
        assert rgb.shape == (240, 320, 3) and depth.dtype == np.uint16 and depth.max() > 0
        # native rates on the sim clock: camera 60 Hz, joints 200 Hz, commands 40 Hz
        span = (s.stream("joints").stamps[-1] - s.stream("joints").stamps[0]) / 1e9
        assert len(s.stream("rgb")) / span == pytest.approx(60, rel=0.1)
        assert len(s.stream("joints")) / span == pytest.approx(200, rel=0.05)
        assert len(s.stream("action")) / span == pytest.approx(40, rel=0.1)
        # the exoskeleton trigger started the episode: the handle is pressed in its first samples
        assert s.stream("exo").extra["trigger"][:3].max() > 0.35
        assert len(s.stream("tactile")) > 0 and s.stream("tactile").values.shape[1] == 22
    assert plays == ["expert", "random"]
    assert out.stdout.count("recorded ") == 2 and out.stdout.count("teleop not engaged ") == 2


@pytest.mark.slow
def test_recorded_dataset_loads_with_lerobot_and_its_sync_matches_the_mcap(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from tactic_data.dataset.inspect import validate

    tmp, _ = recorded
    root = tmp / "ds"
    deltas = [k * 0.025 for k in range(-2, 9)]
    ds = LeRobotDataset("test/rec", root=root, delta_timestamps={F.RGB: deltas, F.DEPTH: deltas, F.STATE: deltas})
    assert ds.meta.total_episodes == 2
    item = ds[30]
    assert item[F.RGB].shape == (11, 3, 240, 320) and item[F.DEPTH].shape == (11, 1, 240, 320)
    assert validate(root) == []
    plain = LeRobotDataset("test/rec", root=root)
    for rec in sidecar.episodes(root, 2):
        s = read_session(tmp / "raw" / rec["raw"])
        j = s.stream("joints")
        ep = plain.meta.episodes[rec["episode_index"]]
        lo, n = int(ep["dataset_from_index"]), int(ep["length"])
        ticks = rec["t0_ns"] + 25_000_000 * np.arange(n)
        state = np.stack([plain[lo + k][F.STATE].numpy() for k in range(0, n, 5)])
        for q in range(7):
            np.testing.assert_allclose(state[:, q], np.interp(ticks[::5], j.stamps, j.values[:, q]), atol=1e-5)
        # depth decodes to the simulator's millimetres (lossless quantiser: <= 2 mm at ~1 m)
        raw_depth = s.stream("depth")
        k = n // 2
        i = np.searchsorted(raw_depth.stamps, ticks[k], side="right") - 1
        truth = raw_depth.frame(int(i)).astype(float)
        got = plain[lo + k][F.DEPTH].numpy()[0]
        near_1m = (truth > 800) & (truth < 1200)
        assert near_1m.sum() > 100 and np.abs(got[near_1m] - truth[near_1m]).max() <= 2.0
        assert rec["play"] in ("expert", "random") and rec["task"] == "maze"


@pytest.mark.slow
def test_kill_9_during_recording_keeps_earlier_episodes_and_a_rerun_continues(tmp_path, kill_9_when):
    raw = tmp_path / "raw"
    cmd = [*TACTIC, "record", f"raw={raw}", "repo_id=test/kill", "episodes=3", "episode_seconds=3",
           "build_after=false", "progress=false", "trigger=auto", f"hydra.run.dir={tmp_path / 'hydra'}"]
    second = raw / "episode_000001.mcap"
    kill_9_when(cmd, lambda: second.exists() and second.stat().st_size > 200_000,
                ended="recording ended before it could be killed")
    first = read_session(raw / "episode_000000.mcap")
    assert first.complete and first.episode.success is not None
    cut = read_session(second)
    assert not cut.complete and len(cut.stream("joints")) > 0
    fixed = read_session(recover(second))
    assert fixed.complete and len(fixed.stream("joints")) == len(cut.stream("joints"))
    before = {p.name: p.read_bytes() for p in raw.glob("episode_00000[01].mcap")}
    out = _record(tmp_path, "episodes=1", "episode_seconds=2", "trigger=auto", "repo_id=test/kill",
                  "build.truncated=skip")
    assert out.returncode == 0, out.stderr[-4000:]
    assert (raw / "episode_000002.mcap").exists()
    assert {p: (raw / p).read_bytes() for p in before} == before  # raw files never rewritten
    # without a seed, the re-run goes on with new scenes: episode_N is scene seed N, not a repeat of seed 0
    assert first.episode.seed == 0 and read_session(raw / "episode_000002.mcap").episode.seed == 2
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("test/kill", root=tmp_path / "ds")
    built = [r["raw"] for r in sidecar.episodes(tmp_path / "ds", ds.meta.total_episodes)]
    assert built == ["episode_000000.mcap", "episode_000002.mcap"]
    assert "episode_000001.mcap" in out.stdout and "incomplete session" in out.stdout


@pytest.mark.slow
def test_camera_replay_of_an_mcap_feeds_the_recording(tmp_path):
    from tactic_data.raw.synthetic import SyntheticStreams, read_code, write_synthetic_session

    src = tmp_path / "replay.mcap"
    write_synthetic_session(src, SyntheticStreams(seconds=4.0, jitter_ms=0.0))
    out = _record(tmp_path, "episodes=1", "episode_seconds=2", "camera_source=replay", f"replay={src}",
                  "trigger=auto", "build_after=false")
    assert out.returncode == 0, out.stderr[-4000:]
    s = read_session(tmp_path / "raw" / "episode_000000.mcap")
    assert s.episode.source == "sim/replay"
    rgb = s.stream("rgb")
    # each recorded frame is the replayed frame at (its time since the replay's start) mod its length
    for i in (0, len(rgb) // 2, len(rgb) - 1):
        idx = read_code(rgb.frame(i), 128)
        assert abs(idx - (rgb.stamps[i] % int(4e9)) / 1e9 * 60) <= 1.5


def test_record_config_errors_are_clear():
    out = subprocess.run([*TACTIC, "record", "play=sometimes", "episodes=1", "build_after=false"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode != 0 and "play must be one of" in out.stderr
    out = subprocess.run([*TACTIC, "record", "episodes=many"], capture_output=True, text=True, timeout=300)
    assert out.returncode != 0 and "episodes" in out.stderr


@pytest.mark.slow
def test_headless_keyboard_trigger_starts_the_episode_on_enter(tmp_path):
    cmd = [*TACTIC, "record", f"raw={tmp_path / 'raw'}", "episodes=1", "episode_seconds=2", "trigger=keyboard",
           "play=random", "build_after=false", "progress=false", f"hydra.run.dir={tmp_path / 'hydra'}"]
    out = subprocess.run(cmd, input="\n", capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-4000:]
    s = read_session(tmp_path / "raw" / "episode_000000.mcap")
    assert s.complete and s.episode.extra["trigger"] == "keyboard" and s.episode.play == "random"
    # no Enter: the recording never starts, and says so
    quick = ["engage_timeout_s=1", "start_timeout_s=1"]
    out = subprocess.run(cmd[:-1] + [f"hydra.run.dir={tmp_path / 'hydra2'}", *quick], input="", capture_output=True,
                         text=True, timeout=300)
    assert out.returncode != 0 and "recording did not start" in out.stderr


@pytest.mark.slow
def test_bench_record_prints_ticks_drops_lateness_and_realtime_factor_as_json():
    import json

    out = subprocess.run([*TACTIC, "bench", "record", "seconds=3"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-4000:]
    fig = json.loads(out.stdout.strip().splitlines()[-1])
    # the task's time limit counts from the scene reset; pairing and the trigger press take a few ticks
    assert fig["bench"] == "record" and 100 <= fig["ticks"] <= 120
    assert fig["ticks"] == pytest.approx(fig["episode_s"] * 40, abs=1)
    for key in ("dropped_ticks", "late_ticks", "late_ticks_in_host_stalls", "teleop_not_engaged_ticks", "lateness_p50_ms", "lateness_p99_ms", "lateness_max_ms", "tick_work_p99_ms",
                "realtime_factor", "ticks_per_s", "raw_mb_per_s"):
        assert isinstance(fig[key], (int, float)), key
    assert 0 < fig["realtime_factor"] <= 1.05
    assert fig["streams"]["joints"]["rate_hz"] == pytest.approx(200, rel=0.02)
    assert fig["streams"]["rgb"]["rate_hz"] == pytest.approx(60, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["side_rollover", "limb_repositioning"])
def test_manikin_tasks_record_with_a_time_limit_override(tmp_path, task):
    out = _record(tmp_path, f"task={task}", "episodes=1", "episode_seconds=1.5", "trigger=auto", "play=expert",
                  "skin_source=direct", "build_after=false")
    assert out.returncode == 0, out.stderr[-4000:]
    s = read_session(tmp_path / "raw" / "episode_000000.mcap")
    assert s.complete and s.episode.task == task and s.episode.play == "expert"
    span = (s.stream("joints").stamps[-1] - s.stream("joints").stamps[0]) / 1e9
    assert 1.0 < span <= 1.5


@pytest.mark.slow
def test_a_leader_arm_on_a_dynamixel_port_teleoperates_the_simulated_robot(tmp_path):
    """exo_source=dynamixel: the leader on a serial port (here the servo emulator's pty stands in for the U2D2),
    held still by a 'person' at the robot's reset pose; the time limit ends the episode."""
    from exoskeleton import ExoCalibration
    from exoskeleton.emulator import EmulatorProcess

    from tactic_data.record.loop import _continuous_shift
    from tactic_data.sim import TacticEnv

    env = TacticEnv("maze")
    q0 = np.asarray(env.reset(seed=0)[0]["q"], float)
    env.close()
    cal = ExoCalibration.from_posture(0.3 * np.ones(7), 0.0, np.zeros(7), [1] * 7, [1.0] * 7)
    cal_path = cal.save(tmp_path / "exo_calibration.json")
    angles = [*map(float, cal.to_exo(q0 - _continuous_shift(q0))), 0.0]
    with EmulatorProcess(angles=angles) as servos:
        out = _record(tmp_path, "episodes=1", "episode_seconds=2", "trigger=auto", "play=expert", "exo=hardware",
                      "exo_source=dynamixel", f"exo.bus.port={servos.port}", f"exo.calibration={cal_path}",
                      "operator=alice", "build_after=false")
    assert out.returncode == 0, out.stderr[-4000:]
    s = read_session(tmp_path / "raw" / "episode_000000.mcap")
    assert s.complete and s.episode.operator == "alice" and s.episode.extra["exo"] == "dynamixel"
    exo = s.stream("exo")
    assert len(exo) > 200  # ~250 Hz bus reads
    np.testing.assert_allclose(exo.values.mean(axis=0), q0 - _continuous_shift(q0), atol=0.01)
    assert np.abs(s.stream("action").values).max() < 0.05  # the leader is still: so is the robot

    bad = _record(tmp_path / "nocal", "episodes=1", "exo=hardware", "exo_source=dynamixel", "exo.bus.port=/dev/null",
                  f"exo.calibration={tmp_path / 'missing.json'}", "build_after=false")
    assert bad.returncode != 0 and "no exoskeleton calibration" in bad.stderr
