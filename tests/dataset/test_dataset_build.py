"""`tactic build`: LeRobot dataset from raw sessions, truthful 40 Hz sync, depth fidelity, refusals, increments."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from tactic_data.dataset import features as F
from tactic_data.dataset import sidecar
from tactic_data.raw.synthetic import CODE_BITS, read_code

TACTIC = [sys.executable, "-m", "tactic_data.cli"]


def _load(root, **kw):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset("test/synthetic", root=root, **kw)


def test_build_makes_a_lerobot_dataset_with_the_contract_features(built):
    _, root, summary = built
    assert len(summary.built) == 2 and summary.frames == sum(e["frames"] for e in summary.built)
    ds = _load(root)
    assert ds.meta.total_episodes == 2 and ds.fps == 40
    assert set(F.VIDEO_KEYS + F.VECTOR_KEYS) <= set(ds.features)
    assert ds.features[F.DEPTH]["info"]["is_depth_map"] is True
    assert ds.meta.stats[F.STATE]["mean"].shape == (7,)
    item = ds[10]
    assert item[F.RGB].shape == (3, 240, 320) and item[F.TACTILE].shape == (22,)
    recs = sidecar.episodes(root, 2)
    assert [r["play"] for r in recs] == ["expert", "random"] and recs[0]["task"] == "3d_maze"
    rep = json.loads(sidecar.sync_report_path(root, 0).read_text())
    assert set(rep["streams"]) >= {"rgb", "depth", "joints", "tactile", "exo", "action"}
    assert rep["streams"]["rgb"]["drops"] == 0 and rep["streams"]["rgb"]["rate_hz"] == pytest.approx(60, rel=0.02)


def test_delta_timestamps_windows_of_11_frames_at_25_ms(built):
    _, root, _ = built
    deltas = [k * 0.025 for k in range(-2, 9)]  # L = 3 frames of history + H = 8 steps ahead
    ds = _load(root, delta_timestamps={F.RGB: deltas, F.DEPTH: deltas, F.STATE: deltas, F.ACTION: deltas,
                                       F.TACTILE: deltas})
    item = ds[40]
    assert item[F.RGB].shape == (11, 3, 240, 320) and item[F.DEPTH].shape == (11, 1, 240, 320)
    assert item[F.STATE].shape == (11, 7) and item[F.ACTION].shape == (11, 7)
    assert not item[f"{F.STATE}_is_pad"].any()
    plain = _load(root)
    for j, k in enumerate(range(38, 49)):
        np.testing.assert_array_equal(item[F.STATE][j].numpy(), plain[k][F.STATE].numpy())
    assert _load(root, delta_timestamps={F.STATE: deltas})[0][f"{F.STATE}_is_pad"].tolist()[:3] == [True, True, False]


def test_depth_decodes_to_metric_depth_within_2mm_at_1m(built):
    _, root, _ = built
    ds = _load(root)
    band = int(240 * 0.25)
    for idx in (0, 37, len(ds) - 1):
        d = ds[idx][F.DEPTH].numpy()[0]  # millimetres
        assert np.abs(d[band:] - 1000.0).max() <= 2.0


def _raw_camera_and_joints(path):
    cam, joints = [], []
    with open(path, "rb") as f:
        for _, ch, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/camera/color/image_raw/compressed", "/robot/joint_states"]):
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            (cam if "camera" in ch.topic else joints).append((stamp, list(msg.position) if "joint" in ch.topic else None))
    cam_st = np.array([s for s, _ in cam])
    j_st = np.array([s for s, _ in joints])
    j_val = np.array([v for _, v in joints])
    return cam_st, j_st, j_val


def test_sync_is_truthful_each_sample_is_the_one_the_rule_picks_from_the_mcap(built):
    raw, root, _ = built
    ds = _load(root)
    for rec in sidecar.episodes(root, 2):
        cam_st, j_st, j_val = _raw_camera_and_joints(raw / rec["raw"])
        ep = ds.meta.episodes[rec["episode_index"]]
        lo, n = int(ep["dataset_from_index"]), int(ep["length"])
        ticks = rec["t0_ns"] + 25_000_000 * np.arange(n)
        assert ticks[0] == max(cam_st[0], j_st[0]) or ticks[0] >= cam_st[0]
        expected_cam = np.searchsorted(cam_st, ticks, side="right") - 1  # latest at or before
        state = np.stack([ds[lo + k][F.STATE].numpy() for k in range(n)])
        for k in range(0, n, 7):
            item = ds[lo + k]
            assert float(item["timestamp"]) == pytest.approx(k * 0.025, abs=1e-6)
            rgb = item[F.RGB].numpy().transpose(1, 2, 0) * 255
            assert read_code(rgb, 128) == expected_cam[k] % (1 << CODE_BITS)
            assert read_code(item[F.DEPTH].numpy()[0], 1250) == expected_cam[k] % (1 << CODE_BITS)
        for j in range(7):
            np.testing.assert_allclose(state[:, j], np.interp(ticks, j_st, j_val[:, j]), atol=1e-6)


def test_gap_and_truncated_sessions_are_refused_saying_why(built):
    _, root, summary = built
    reasons = {r["raw"].rsplit("/", 1)[-1]: " ".join(r["reasons"]) for r in summary.refused}
    assert "gap of" in reasons["episode_000002.mcap"] and "'rgb'" in reasons["episode_000002.mcap"]
    assert "incomplete session" in reasons["episode_000003.mcap"]
    logged = sidecar.read_jsonl(sidecar.sidecar_dir(root) / "refused.jsonl")
    assert {r["raw"].rsplit("/", 1)[-1] for r in logged} >= {"episode_000002.mcap", "episode_000003.mcap"}


def test_build_is_incremental_and_recovers_truncated_on_request(built, tmp_path, raw_sessions):
    from tactic_data.dataset.build import BuildConfig, build

    raw, root, _ = built
    raw2, root2 = tmp_path / "raw", tmp_path / "ds"
    shutil.copytree(raw, raw2)
    shutil.copytree(root, root2)
    (raw2 / "episode_000002.mcap").unlink()
    raw_sessions(raw2, 1, seconds=2.0, start=4)
    s = build(BuildConfig(raw=str(raw2), repo_id="test/synthetic", root=str(root2), progress=False,
                          truncated="recover"))
    assert [r["raw"] for r in s.built] == ["episode_000003.mcap", "episode_000004.mcap"]
    assert len(s.skipped) == 2 and s.built[0]["complete"] is False
    ds = _load(root2)
    assert ds.meta.total_episodes == 4 and len(ds) == sum(r["frames"] for r in sidecar.episodes(root2, 4))
    again = build(BuildConfig(raw=str(raw2), repo_id="test/synthetic", root=str(root2), progress=False,
                              truncated="recover"))
    assert again.built == [] and len(again.skipped) == 4


def test_build_keeps_stderr_to_warnings(tmp_path, raw_sessions, capfd):
    """libav's info lines (libx264's ~700-character options banner per episode) stay off the terminal during a
    build, and libav's default level is back afterwards."""
    import av.logging

    from tactic_data.dataset.build import BuildConfig, build

    raw_sessions(tmp_path / "raw", 1, seconds=1.0)
    capfd.readouterr()
    s = build(BuildConfig(raw=str(tmp_path / "raw"), repo_id="test/quiet", root=str(tmp_path / "ds"), progress=False))
    assert len(s.built) == 1
    err = capfd.readouterr().err
    assert "x264" not in err and "options:" not in err, err[:300]
    assert av.logging.get_level() is None  # PyAV's own Python logging is left as it was (off)


def test_ros2_bag_with_realsense_topics_is_ingested_through_a_topic_map(tmp_path):
    from mcap_ros2.writer import Writer

    from tactic_data.raw import schemas

    bag = tmp_path / "rs_bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  storage_identifier: mcap\n")
    names = ["finger_joint", *(f"joint_{i}" for i in range(7, 0, -1))]  # other order + a gripper joint
    with open(bag / "rs_bag_0.mcap", "wb") as f:
        w = Writer(f)
        sch = {n: w.register_msgdef(n, schemas.msgdef(n)) for n in (schemas.IMAGE, schemas.CAMERA_INFO,
                                                                    schemas.JOINT_STATE)}
        for k in range(61):  # 2 s at 30 Hz camera
            t = 5_000_000_000 + k * 33_333_333
            hdr = {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": "camera_color_optical_frame"}
            rgb = np.full((480, 640, 3), (k * 4) % 256, np.uint8)
            w.write_message("/camera/camera/color/image_raw", sch[schemas.IMAGE],
                            {"header": hdr, "height": 480, "width": 640, "encoding": "rgb8", "is_bigendian": 0,
                             "step": 1920, "data": rgb.tobytes()}, log_time=t)
            depth = np.full((480, 640), 1000, np.uint16)
            w.write_message("/camera/camera/aligned_depth_to_color/image_raw", sch[schemas.IMAGE],
                            {"header": hdr, "height": 480, "width": 640, "encoding": "16UC1", "is_bigendian": 0,
                             "step": 1280, "data": depth.tobytes()}, log_time=t)
            if k == 0:
                w.write_message("/camera/camera/color/camera_info", sch[schemas.CAMERA_INFO],
                                {"header": hdr, "height": 480, "width": 640, "distortion_model": "plumb_bob",
                                 "d": [0.0] * 5, "k": [600, 0, 320, 0, 600, 240, 0, 0, 1], "r": [1, 0, 0, 0, 1, 0, 0, 0, 1],
                                 "p": [600, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0], "binning_x": 0, "binning_y": 0,
                                 "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}},
                                log_time=t)
        for k in range(201):  # 100 Hz joints
            t = 5_000_000_000 + k * 10_000_000
            pos = [0.5] + [0.01 * k * (i + 1) for i in range(7)][::-1]  # joint_7 ... joint_1
            w.write_message("/joint_states", sch[schemas.JOINT_STATE],
                            {"header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": ""},
                             "name": names, "position": pos, "velocity": [], "effort": []}, log_time=t)
        w.finish()
    root = tmp_path / "ds"
    out = subprocess.run([*TACTIC, "build", f"raw={bag}", f"root={root}", "repo_id=test/rs", "topics=realsense",
                          "width=320", "height=240", "default_task=side_rollover", "progress=false"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "built 1 episode(s)" in out.stdout and "encoders: fast (h264 ultrafast colour" in out.stdout
    chatter = out.stdout + out.stderr
    assert "Using video codec" not in chatter and "264 - core" not in chatter  # one summary, no codec chatter
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("test/rs", root=root)
    assert ds.meta.total_episodes == 1 and ds[0][F.RGB].shape == (3, 240, 320)
    item = ds[20]  # t = 0.5 s -> joint_i = 0.01 * 50 * i
    np.testing.assert_allclose(item[F.STATE].numpy(), [0.5 * (i + 1) for i in range(7)], atol=1e-5)
    np.testing.assert_allclose(item[F.VELOCITY].numpy(), [(i + 1) for i in range(7)], rtol=1e-3)  # from positions
    assert np.abs(item[F.DEPTH].numpy() - 1000).max() <= 2
    rec = sidecar.episodes(root, 1)[0]
    assert rec["task"] == "side_rollover" and rec["source"] == "ros2bag"
    np.testing.assert_allclose(rec["K"][0], [300, 0, 160])  # intrinsics scaled to the dataset size
    rep = json.loads(sidecar.sync_report_path(root, 0).read_text())
    assert rep["streams"]["tactile"]["rule"] == "missing"


def test_build_cli_rejects_a_wrong_type_naming_the_key():
    out = subprocess.run([*TACTIC, "build", "width=wide"], capture_output=True, text=True, timeout=300)
    assert out.returncode != 0 and "width" in (out.stderr + out.stdout)
