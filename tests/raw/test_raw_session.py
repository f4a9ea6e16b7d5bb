"""Raw MCAP sessions: ROS 2 schemas readable by stock readers, crash safety, never overwriting, clear errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from tactic_data.raw import EpisodeInfo, RawSessionError, SessionWriter, read_session, recover
from tactic_data.raw.synthetic import SyntheticStreams, joint_positions, write_synthetic_session


@pytest.fixture(scope="module")
def session_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("raw") / "episode_000000.mcap"
    write_synthetic_session(path, SyntheticStreams(seconds=2.0, jitter_ms=0.0),
                            EpisodeInfo(task="3d_maze", play="random", operator="sim-operator", seed=7))
    return path


def test_stock_mcap_reader_sees_indexed_chunked_ros2_file(session_path):
    with open(session_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes, "file must be chunked and indexed"
        assert reader.get_header().profile == "ros2"
        schemas = {s.name for s in summary.schemas.values()}
        assert {"sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo",
                "sensor_msgs/msg/JointState", "tf2_msgs/msg/TFMessage", "tactic_msgs/msg/SkinForces"} <= schemas
        counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
        assert counts["/camera/color/image_raw/compressed"] == 121  # 60 Hz over 2 s
        assert counts["/robot/joint_states"] == 201
        # Every message decodes with the stock ROS 2 decoder (what Foxglove / ros2 bag rely on).
        topics = {}
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=["/camera/depth/image_rect_raw",
                                                                                 "/skin/forces", "/tf_static"]):
            topics.setdefault(channel.topic, decoded)
        depth = topics["/camera/depth/image_rect_raw"]
        assert depth.encoding == "16UC1" and depth.width == 320 and depth.height == 240
        img = np.frombuffer(depth.data, "<u2").reshape(240, 320)
        assert img[-1, -1] == 1000  # millimetres, lossless
        assert len(topics["/skin/forces"].force) == 22
        assert topics["/tf_static"].transforms[0].child_frame_id == "camera_color_optical_frame"
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["tactic.episode"]["task"] == "3d_maze" and meta["tactic.episode"]["play"] == "random"


def test_read_session_returns_typed_streams_and_episode(session_path):
    s = read_session(session_path)
    assert s.complete and s.truncation == ""
    assert s.episode.play == "random" and s.episode.success is True and s.episode.seed == 7
    j = s.stream("joints")
    t = (j.stamps - j.stamps[0]) * 1e-9
    np.testing.assert_allclose(j.values, joint_positions(t), atol=1e-12)
    assert s.stream("rgb").frame(0).shape == (240, 320, 3)
    assert s.stream("depth").frame(5).dtype == np.uint16
    assert s.K.shape == (3, 3) and s.image_size == (320, 240)
    np.testing.assert_allclose(s.extrinsics[:3, 3], [1.2, 0.0, 0.9])
    assert s.stream("exo").extra["trigger"][0] == 1.0


def test_raw_files_are_never_overwritten(session_path):
    before = session_path.read_bytes()
    with pytest.raises(RawSessionError, match="never overwritten"):
        SessionWriter(session_path, EpisodeInfo(task="3d_maze"))
    assert session_path.read_bytes() == before


def test_corrupt_truncated_and_foreign_files_give_errors_naming_file(tmp_path, session_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not an mcap file at all")
    with pytest.raises(RawSessionError, match=r"junk\.mcap: not an MCAP file"):
        read_session(junk)
    cut = tmp_path / "cut.mcap"
    data = session_path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    s = read_session(cut)
    assert not s.complete and "truncated" in s.truncation
    assert 0 < len(s.stream("joints")) < 201
    stub = tmp_path / "stub.mcap"
    stub.write_bytes(data[:20])
    with pytest.raises(RawSessionError, match="stub.mcap"):
        read_session(stub)
    with pytest.raises(RawSessionError, match=r"missing stream 'tactile'"):
        only_cam = tmp_path / "cam.mcap"
        w = SessionWriter(only_cam, EpisodeInfo(task="3d_maze"))
        w.write_joints(0, np.zeros(7), np.zeros(7))
        w.close()
        read_session(only_cam).stream("tactile")
    with pytest.raises(RawSessionError, match="no such file"):
        read_session(tmp_path / "absent.mcap")


_WRITER = r"""
import sys, time, numpy as np
from tactic_data.raw import SessionWriter, EpisodeInfo
w = SessionWriter(sys.argv[1], EpisodeInfo(task="3d_maze", play="expert"), flush_interval_s=0.2)
t0 = time.monotonic_ns()
rgb = np.zeros((120, 160, 3), np.uint8); depth = np.full((120, 160), 900, np.uint16)
i = 0
while True:
    t = time.monotonic_ns() - t0
    w.write_joints(t, np.full(7, i * 1e-3), np.zeros(7))
    if i % 4 == 0:
        w.write_rgb(t, rgb); w.write_depth(t, depth)
    print(t, flush=True)
    i += 1
    time.sleep(0.005)
"""


def test_kill_9_mid_episode_loses_only_the_unflushed_tail(tmp_path):
    path = tmp_path / "episode_000000.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(path)], stdout=subprocess.PIPE, text=True)
    stamps = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            stamps.append(int(line))
            if stamps[-1] - stamps[0] > 1.5e9:
                break
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    s = read_session(path)
    assert not s.complete and s.episode.task == "3d_maze"
    joints = s.stream("joints")
    assert len(joints) > 50
    lost_s = (stamps[-1] - joints.stamps[-1]) * 1e-9
    assert lost_s < 0.5, f"lost {lost_s:.2f} s, more than the flush interval allows"
    # What was read is exactly what was written, in order.
    np.testing.assert_allclose(joints.values[:, 0], np.arange(len(joints)) * 1e-3)
    fixed = recover(path)
    assert fixed.name == "episode_000000.recovered.mcap" and path.exists()
    r = read_session(fixed)
    assert r.complete and len(r.stream("joints")) == len(joints)
    with open(fixed, "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count > 0
    with pytest.raises(RawSessionError, match="never overwritten"):
        recover(path)


def test_fast_image_decoding_equals_the_generic_ros2_decoder(tmp_path):
    """Images are read without the generic CDR decoder (it copies every frame); both must agree, for our
    CompressedImage/16UC1 files and for Image messages with odd-length strings (CDR alignment)."""
    from mcap_ros2.writer import Writer as Ros2Writer

    from tactic_data.raw import schemas
    from tactic_data.raw.reader import _fast_image

    path = tmp_path / "images.mcap"
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        img = w.register_msgdef(schemas.IMAGE, schemas.msgdef(schemas.IMAGE))
        comp = w.register_msgdef(schemas.COMPRESSED_IMAGE, schemas.msgdef(schemas.COMPRESSED_IMAGE))
        rng = np.random.default_rng(0)
        for i, (frame_id, enc) in enumerate([("c", "rgb8"), ("cam_optical", "16UC1"), ("ab", "bgra8"), ("", "mono16")]):
            hdr = {"stamp": {"sec": 3 + i, "nanosec": 123456789 - i}, "frame_id": frame_id}
            data = rng.integers(0, 256, 5 * 7 + i, dtype=np.uint8).tobytes()
            w.write_message("/img", img, {"header": hdr, "height": 5, "width": 7, "encoding": enc,
                                          "is_bigendian": i % 2, "step": 7 + i, "data": data}, log_time=i)
            w.write_message("/comp", comp, {"header": hdr, "format": enc + " png"[: i + 1], "data": data}, log_time=i)
        w.finish()
    session = tmp_path / "session.mcap"
    write_synthetic_session(session, SyntheticStreams(seconds=0.3, jitter_ms=0.0))
    seen = Counter()
    for p, _, a, b in _decoded_both_ways((path, session), (schemas.IMAGE, schemas.COMPRESSED_IMAGE), _fast_image):
        assert bytes(b.data) == bytes(a.data)
        for k in ("format", "height", "width", "encoding", "is_bigendian", "step"):
            if hasattr(a, k):
                assert getattr(b, k) == getattr(a, k), k
        seen[p] += 1
    assert seen[path] >= 8 and seen[session] >= 8


def test_fast_vector_decoding_equals_the_generic_ros2_decoder(tmp_path):
    """JointState / SkinForces are read with one struct call per field; they must decode exactly as the generic
    decoder does, including empty arrays (a command carries velocities only) and odd-length strings."""
    from mcap_ros2.writer import Writer as Ros2Writer

    from tactic_data.raw import schemas
    from tactic_data.raw.reader import _fast_vector

    path = tmp_path / "vectors.mcap"
    rng = np.random.default_rng(1)
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        js = w.register_msgdef(schemas.JOINT_STATE, schemas.msgdef(schemas.JOINT_STATE))
        sf = w.register_msgdef(schemas.SKIN_FORCES, schemas.msgdef(schemas.SKIN_FORCES))
        for i in range(12):
            hdr = {"stamp": {"sec": i, "nanosec": 1000 * i + 7}, "frame_id": "base_link"[: i % 9]}
            names = [f"j{k}" * (1 + (k + i) % 3) for k in range(i % 8)]
            vals = lambda: rng.normal(size=len(names)).tolist() if rng.random() < 0.7 else []  # noqa: E731
            w.write_message("/js", js, {"header": hdr, "name": names, "position": vals(), "velocity": vals(),
                                        "effort": vals()}, log_time=i)
            w.write_message("/sf", sf, {"header": hdr, "name": names, "force": rng.normal(size=i % 5).tolist(),
                                        "status": bytes(rng.integers(0, 5, i % 3, dtype=np.uint8))}, log_time=i)
        w.finish()
    session = tmp_path / "session.mcap"
    write_synthetic_session(session, SyntheticStreams(seconds=0.3, jitter_ms=0.0))
    seen = Counter()
    for p, schema, a, b in _decoded_both_ways((path, session), (schemas.JOINT_STATE, schemas.SKIN_FORCES),
                                              lambda name, data: _fast_vector(name, data, {})):
        assert list(b.name) == list(a.name)
        fields = ("position", "velocity", "effort") if schema == schemas.JOINT_STATE else ("force",)
        for k in fields:
            np.testing.assert_array_equal(np.asarray(getattr(b, k), float), np.asarray(getattr(a, k), float))
        if schema == schemas.SKIN_FORCES:
            assert bytes(b.status) == bytes(a.status)
        seen[p] += 1
    assert seen[path] > 0 and seen[session] > 0
    # a cut message is not guessed at: the generic decoder gets it (and reports what is wrong)
    data = next(d for _, d in _cdr_messages(path, (schemas.JOINT_STATE,)))
    assert _fast_vector(schemas.JOINT_STATE, data[:-3], {}) is None


def _decoded_both_ways(paths, schema_names: tuple[str, ...], fast):
    """(path, schema name, generic message, ``fast`` message) of every message of ``paths`` whose schema is one
    of ``schema_names``; the fast decoder must decode each, with the generic decoder's header."""
    factory = DecoderFactory()
    for p in paths:
        for schema, data in _cdr_messages(p, schema_names):
            a, b = factory.decoder_for("cdr", schema)(data), fast(schema.name, data)
            assert b is not None
            assert (b.header.stamp.sec, b.header.stamp.nanosec, b.header.frame_id) == \
                (a.header.stamp.sec, a.header.stamp.nanosec, a.header.frame_id)
            yield p, schema.name, a, b


def _cdr_messages(path: Path, schema_names: tuple[str, ...]):
    """(schema, CDR bytes) of every message of ``path`` whose schema is one of ``schema_names``, in file order."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    found, channels = {}, {}
    for rec in StreamReader(str(path)).records:
        if isinstance(rec, Schema):
            found[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message) and found[channels[rec.channel_id].schema_id].name in schema_names:
            yield found[channels[rec.channel_id].schema_id], rec.data
