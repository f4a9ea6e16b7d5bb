"""Write one episode as an MCAP file in ROS 2 schemas (chunked, indexed, zstd).

Crash safety: the file is opened exclusively (an existing raw file is never overwritten), chunks are
closed and handed to the OS at least every ``flush_interval_s`` of session time (and whenever they
reach ``chunk_size``), so a kill -9 loses at most that tail. What is on disk then is a valid MCAP prefix
without a footer, which :func:`tactic_data.raw.read_session` reads and :func:`tactic_data.raw.recover`
finalises into a new file.
"""

from __future__ import annotations

import json
import os
import re
import threading
from pathlib import Path

import cv2
import numpy as np
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer as Ros2Writer

from tactic_data.raw import schemas
from tactic_data.raw.episode import METADATA_END, METADATA_START, EpisodeInfo
from tactic_data.raw.errors import RawSessionError
from tactic_data.raw.topics import TopicMap

EPISODE_GLOB = "episode_*.mcap"
_EPISODE_RE = re.compile(r"episode_(\d+)\.mcap$")


def next_episode_index(directory: str | Path) -> int:
    """The index N of the next ``episode_NNNNNN.mcap`` in ``directory``: one past the highest there (partial
    files count: an index is never reused); 0 for an empty or missing directory."""
    directory = Path(directory)
    if not directory.is_dir():
        return 0
    taken = [int(m.group(1)) for p in directory.iterdir() if (m := _EPISODE_RE.search(p.name))]
    return max(taken, default=-1) + 1


def next_episode_path(directory: str | Path) -> Path:
    """``<dir>/episode_NNNNNN.mcap`` after the highest index there (partial files count: never reused)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return directory / f"episode_{next_episode_index(directory):06d}.mcap"


def _stamp(ns: int) -> dict:
    return {"sec": int(ns // 1_000_000_000), "nanosec": int(ns % 1_000_000_000)}


def _header(ns: int, frame_id: str) -> dict:
    return {"stamp": _stamp(ns), "frame_id": frame_id}


def _quaternion(R: np.ndarray) -> dict:
    # Shepperd's method on a proper rotation matrix.
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


class SessionWriter:
    """One raw session (episode). Use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path, episode: EpisodeInfo, topics: TopicMap | None = None,
                 chunk_size: int = 1 << 20, flush_interval_s: float = 0.5, color_format: str = "jpeg",
                 jpeg_quality: int = 90, fsync: bool = False, joint_names: list[str] | None = None):
        from tactic_data.robot import TAXELS, gen3

        if color_format not in ("jpeg", "png"):
            raise ValueError(f"color_format must be jpeg or png, got {color_format!r}")
        self.path = Path(path)
        self.topics = topics or TopicMap()
        self.episode = episode
        self._color_format = color_format
        self._jpeg_quality = int(jpeg_quality)
        self._fsync = fsync
        self._flush_ns = int(flush_interval_s * 1e9)
        self._last_flush_ns: int | None = None
        self._joint_names = list(joint_names or gen3.JOINT_NAMES)
        self._pad_names = [t.name for t in TAXELS]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._file = open(self.path, "xb")  # exclusive: raw files are never overwritten
        except FileExistsError:
            raise RawSessionError(self.path, "already exists; raw sessions are never overwritten") from None
        self._ros = Ros2Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._schemas = {name: self._ros.register_msgdef(name, schemas.msgdef(name)) for name in schemas.MESSAGE_TYPES}
        self._counts: dict[str, int] = {}
        self._closed = False
        # streams may come from several threads (the control loop, the camera's render thread): one at a time
        self._lock = threading.RLock()
        self._ros.add_metadata(METADATA_START, episode.to_metadata())
        self._flush()

    # ── streams ────────────────────────────────────────────────────────────
    def _write(self, role: str, schema: str, msg: dict, stamp_ns: int) -> None:
        with self._lock:
            if self._closed:
                raise RawSessionError(self.path, f"write of {role} after close")
            topic = self.topics.topic(role)
            seq = self._counts.get(role, 0)
            self._ros.write_message(topic, self._schemas[schema], msg, log_time=int(stamp_ns),
                                    publish_time=int(stamp_ns), sequence=seq)
            self._counts[role] = seq + 1
            if self._last_flush_ns is None:
                self._last_flush_ns = int(stamp_ns)
            elif stamp_ns - self._last_flush_ns >= self._flush_ns:
                self._flush()
                self._last_flush_ns = int(stamp_ns)

    def write_camera_info(self, stamp_ns: int, K: np.ndarray, width: int, height: int,
                          frame_id: str = "camera_color_optical_frame") -> None:
        """Intrinsics of the colour and (aligned) depth streams (both share K in our camera)."""
        K = np.asarray(K, dtype=float).reshape(3, 3)
        P = np.zeros((3, 4))
        P[:, :3] = K
        msg = {"header": _header(stamp_ns, frame_id), "height": int(height), "width": int(width),
               "distortion_model": "plumb_bob", "d": [0.0] * 5, "k": K.ravel().tolist(),
               "r": np.eye(3).ravel().tolist(), "p": P.ravel().tolist(), "binning_x": 0, "binning_y": 0,
               "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False}}
        self._write("rgb_info", schemas.CAMERA_INFO, msg, stamp_ns)
        self._write("depth_info", schemas.CAMERA_INFO, msg, stamp_ns)

    def write_static_tf(self, stamp_ns: int, T_parent_child: np.ndarray, parent: str | None = None,
                        child: str | None = None) -> None:
        """Camera extrinsics: pose of ``child`` (the camera optical frame) in ``parent`` (the robot base)."""
        T = np.asarray(T_parent_child, dtype=float)
        tr = {"header": _header(stamp_ns, parent or self.topics.base_frame),
              "child_frame_id": child or self.topics.camera_frame,
              "transform": {"translation": dict(zip("xyz", map(float, T[:3, 3]))), "rotation": _quaternion(T[:3, :3])}}
        self._write("tf_static", schemas.TF_MESSAGE, {"transforms": [tr]}, stamp_ns)

    def write_rgb(self, stamp_ns: int, rgb: np.ndarray, frame_id: str = "camera_color_optical_frame") -> None:
        """Colour (H, W, 3) uint8 RGB, compressed (jpeg: lossy, png: lossless)."""
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
        bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
        if self._color_format == "jpeg":
            ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, self._jpeg_quality])
        else:
            ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 1])
        if not ok:
            raise RawSessionError(self.path, "colour image encoding failed")
        self._write("rgb", schemas.COMPRESSED_IMAGE,
                    {"header": _header(stamp_ns, frame_id), "format": f"rgb8; {self._color_format} compressed bgr8",
                     "data": buf.tobytes()}, stamp_ns)

    def write_depth(self, stamp_ns: int, depth_mm: np.ndarray, frame_id: str = "camera_color_optical_frame") -> None:
        """Depth (H, W) uint16 millimetres, lossless (16UC1; the MCAP chunk compression shrinks it)."""
        d = np.asarray(depth_mm)
        if d.ndim == 3 and d.shape[2] == 1:
            d = d[..., 0]
        if d.ndim != 2 or d.dtype != np.uint16:
            raise ValueError(f"depth must be (H, W) uint16 millimetres, got {d.shape} {d.dtype}")
        h, w = d.shape
        self._write("depth", schemas.IMAGE,
                    {"header": _header(stamp_ns, frame_id), "height": h, "width": w, "encoding": "16UC1",
                     "is_bigendian": 0, "step": 2 * w, "data": np.ascontiguousarray(d, dtype="<u2").tobytes()},
                    stamp_ns)

    def write_camera_frame(self, stamp_ns: int, rgb: np.ndarray, depth_mm: np.ndarray) -> None:
        """One camera sample: colour and aligned depth at the same instant."""
        self.write_rgb(stamp_ns, rgb)
        self.write_depth(stamp_ns, depth_mm)

    def write_joints(self, stamp_ns: int, q, dq, tau=None) -> None:
        """Robot joint state: q (rad), dq (rad/s), tau (N·m)."""
        self._write("joints", schemas.JOINT_STATE, self._joint_msg(stamp_ns, "base_link", q, dq, tau), stamp_ns)

    def write_action(self, stamp_ns: int, dq_cmd) -> None:
        """Commanded joint velocities (rad/s) in JointState.velocity."""
        self._write("action", schemas.JOINT_STATE, self._joint_msg(stamp_ns, "base_link", None, dq_cmd, None), stamp_ns)

    def write_exo(self, stamp_ns: int, q, trigger: float) -> None:
        """Leader-arm joint positions (rad, mapped to the robot's joints) and the trigger (0..1) as 'trigger'."""
        q = [float(v) for v in q] + [float(trigger)]
        msg = {"header": _header(stamp_ns, "exoskeleton"), "name": [*self._joint_names, "trigger"],
               "position": q, "velocity": [], "effort": []}
        self._write("exo", schemas.JOINT_STATE, msg, stamp_ns)

    def write_tactile(self, stamp_ns: int, forces, status=None) -> None:
        """Filtered skin forces (N), one per pad in TAXELS order, with per-pad status codes."""
        f = [float(v) for v in forces]
        if len(f) != len(self._pad_names):
            raise ValueError(f"tactile needs {len(self._pad_names)} forces, got {len(f)}")
        st = bytes(np.zeros(len(f), np.uint8) if status is None else np.asarray(status, np.uint8))
        self._write("tactile", schemas.SKIN_FORCES,
                    {"header": _header(stamp_ns, "skin"), "name": self._pad_names, "force": f, "status": st}, stamp_ns)

    def _joint_msg(self, stamp_ns, frame, q, dq, tau) -> dict:
        as_list = (lambda v: [] if v is None else [float(x) for x in np.asarray(v).ravel()])
        return {"header": _header(stamp_ns, frame), "name": self._joint_names, "position": as_list(q),
                "velocity": as_list(dq), "effort": as_list(tau)}

    # ── lifecycle ─────────────────────────────────────────────────────────
    @property
    def counts(self) -> dict[str, int]:
        with self._lock:
            return dict(self._counts)

    def _flush(self) -> None:
        self._ros._writer.flush()  # closes the open chunk and flushes the stream (mcap has no public hook here)
        if self._fsync:
            os.fsync(self._file.fileno())

    def close(self, success: bool | None = None, notes: str | None = None, **extra: str) -> None:
        """End the episode: record its outcome, write the summary (index, statistics) and the footer."""
        with self._lock:
            self._close(success, notes, extra)

    def _close(self, success: bool | None, notes: str | None, extra: dict) -> None:
        if self._closed:
            return
        end = {"success": json.dumps(success)}
        if notes is not None:
            end["notes"] = notes
        end.update({k: str(v) for k, v in extra.items()})
        self._ros.add_metadata(METADATA_END, end)
        self._ros.finish()
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())
        self._file.close()
        self._closed = True

    def abort(self) -> None:
        """Stop without an outcome (the file stays, readable, marked incomplete: no end record)."""
        with self._lock:
            if self._closed:
                return
            self._flush()
            self._file.close()
            self._closed = True

    def __enter__(self) -> "SessionWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close(self.episode.success)
        else:
            self.abort()
