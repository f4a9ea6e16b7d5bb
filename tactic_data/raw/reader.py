"""Read a raw session (ours or a ROS 2 bag) into typed streams; recover a truncated file.

A file is read record by record (:class:`mcap.stream_reader.StreamReader`, CRCs checked), so a file
cut short by a crash yields every complete chunk before the cut (``RawSession.complete`` is False and
``truncation`` says where). Images stay encoded until asked for (:meth:`ImageStream.frame`), so a build
decodes only the frames the 40 Hz grid picks.
"""

from __future__ import annotations

import logging
import struct
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader
from mcap_ros2.decoder import DecoderFactory

from tactic_data.raw import schemas
from tactic_data.raw.episode import METADATA_END, METADATA_START, EpisodeInfo
from tactic_data.raw.errors import RawSessionError
from tactic_data.raw.topics import TopicMap

log = logging.getLogger(__name__)


@dataclass
class VectorStream:
    """Samples of a vector stream: ``stamps`` (n,) int64 ns, ``values`` (n, d) float64."""

    role: str
    topic: str
    stamps: np.ndarray
    values: np.ndarray
    names: list[str] = field(default_factory=list)
    extra: dict[str, np.ndarray] = field(default_factory=dict)  # e.g. joints: velocity, effort; exo: trigger

    def __len__(self) -> int:
        return len(self.stamps)


@dataclass
class ImageStream:
    """Encoded image messages; :meth:`frame` decodes one (colour: (H, W, 3) uint8 RGB; depth: (H, W) uint16 mm)."""

    role: str
    topic: str
    stamps: np.ndarray
    messages: list  # decoded ROS messages (image bytes still encoded)
    depth_unit_m: float = 0.001
    path: str = ""

    def __len__(self) -> int:
        return len(self.stamps)

    def frame(self, i: int) -> np.ndarray:
        msg = self.messages[i]
        if hasattr(msg, "format"):  # CompressedImage
            return self._decode_compressed(msg)
        return self._decode_raw(msg)

    def _decode_compressed(self, msg) -> np.ndarray:
        flag = cv2.IMREAD_UNCHANGED if self.role == "depth" else cv2.IMREAD_COLOR
        img = cv2.imdecode(np.frombuffer(bytes(msg.data), np.uint8), flag)
        if img is None:
            raise RawSessionError(self.path, f"{self.topic}: cannot decode a {msg.format!r} image")
        if self.role == "depth":
            return self._depth_to_mm(img)
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)

    def _decode_raw(self, msg) -> np.ndarray:
        h, w, enc = int(msg.height), int(msg.width), msg.encoding.lower()
        buf = bytes(msg.data)
        order = ">" if msg.is_bigendian else "<"
        if enc in ("rgb8", "bgr8"):
            img = np.frombuffer(buf, np.uint8).reshape(h, int(msg.step))[:, : 3 * w].reshape(h, w, 3)
            return img[..., ::-1].copy() if enc == "bgr8" else img.copy()
        if enc in ("rgba8", "bgra8"):
            img = np.frombuffer(buf, np.uint8).reshape(h, int(msg.step))[:, : 4 * w].reshape(h, w, 4)[..., :3]
            return img[..., ::-1].copy() if enc == "bgra8" else img.copy()
        if enc in ("16uc1", "mono16"):
            d = np.frombuffer(buf, f"{order}u2").reshape(h, int(msg.step) // 2)[:, :w]
            return self._depth_to_mm(d)
        if enc == "32fc1":
            d = np.frombuffer(buf, f"{order}f4").reshape(h, int(msg.step) // 4)[:, :w]
            return np.clip(np.nan_to_num(d * 1000.0, nan=0.0, posinf=0.0), 0, 65535).astype(np.uint16)
        raise RawSessionError(self.path, f"{self.topic}: unsupported image encoding {msg.encoding!r}")

    def _depth_to_mm(self, d: np.ndarray) -> np.ndarray:
        if d.dtype != np.uint16:
            raise RawSessionError(self.path, f"{self.topic}: depth must be 16-bit, got {d.dtype}")
        if abs(self.depth_unit_m - 0.001) < 1e-12:
            return np.ascontiguousarray(d, dtype=np.uint16)
        return np.clip(np.rint(d.astype(np.float64) * self.depth_unit_m * 1000.0), 0, 65535).astype(np.uint16)


@dataclass
class RawSession:
    path: Path
    episode: EpisodeInfo | None  # None when the file has no tactic episode record (a foreign bag)
    streams: dict[str, VectorStream | ImageStream]
    K: np.ndarray | None  # (3, 3) colour intrinsics
    image_size: tuple[int, int] | None  # (width, height) from CameraInfo
    extrinsics: np.ndarray | None  # (4, 4) camera optical frame in the robot base
    complete: bool  # footer present and episode end recorded
    truncation: str = ""  # why it is incomplete (empty when complete)
    topics_seen: dict[str, str] = field(default_factory=dict)  # topic -> schema name

    def stream(self, role: str):
        if role not in self.streams:
            raise RawSessionError(self.path, f"missing stream '{role}' (no messages on the topic map's topic for it; "
                                             f"topics in the file: {sorted(self.topics_seen)})")
        return self.streams[role]


class _Stamp:
    __slots__ = ("sec", "nanosec")

    def __init__(self, sec: int, nanosec: int):
        self.sec, self.nanosec = sec, nanosec


class _Header:
    __slots__ = ("stamp", "frame_id")

    def __init__(self, stamp: _Stamp, frame_id: str):
        self.stamp, self.frame_id = stamp, frame_id


class _CompressedImage:
    """sensor_msgs/msg/CompressedImage, the image bytes left in the chunk's buffer (no copy)."""

    __slots__ = ("header", "format", "data")

    def __init__(self, header, fmt, data):
        self.header, self.format, self.data = header, fmt, data


class _Image:
    """sensor_msgs/msg/Image, the pixel bytes left in the chunk's buffer (no copy)."""

    __slots__ = ("header", "height", "width", "encoding", "is_bigendian", "step", "data")

    def __init__(self, header, height, width, encoding, is_bigendian, step, data):
        self.header, self.height, self.width, self.encoding = header, height, width, encoding
        self.is_bigendian, self.step, self.data = is_bigendian, step, data


def _fast_image(schema: str, data: bytes):
    """Decode an Image / CompressedImage message's CDR (little-endian) without copying its pixels:
    a long session holds thousands of frames, and the generic decoder copies each one. Returns None
    for anything it does not handle (big-endian CDR), which then goes through the generic decoder."""
    if data[:2] != b"\x00\x01":  # encapsulation: CDR little-endian
        return None
    view = memoryview(data)
    u32 = struct.Struct("<I").unpack_from
    pos = 4

    def align(p: int, n: int) -> int:
        return p + (-(p - 4) % n)

    def string(p: int) -> tuple[str, int]:
        p = align(p, 4)
        n = u32(data, p)[0]
        return bytes(view[p + 4: p + 4 + n]).rstrip(b"\x00").decode(), p + 4 + n

    sec, nsec = struct.unpack_from("<iI", data, pos)
    frame_id, pos = string(pos + 8)
    header = _Header(_Stamp(sec, nsec), frame_id)
    if schema == schemas.COMPRESSED_IMAGE:
        fmt, pos = string(pos)
        pos = align(pos, 4)
        n = u32(data, pos)[0]
        return _CompressedImage(header, fmt, view[pos + 4: pos + 4 + n])
    pos = align(pos, 4)
    height, width = struct.unpack_from("<II", data, pos)
    encoding, pos = string(pos + 8)
    big = data[pos]
    pos = align(pos + 1, 4)
    step = u32(data, pos)[0]
    pos += 4
    n = u32(data, pos)[0]
    return _Image(header, height, width, encoding, big, step, view[pos + 4: pos + 4 + n])


class _JointState:
    """sensor_msgs/msg/JointState as decoded by :func:`_fast_vector`."""

    __slots__ = ("header", "name", "position", "velocity", "effort")

    def __init__(self, header, name, position, velocity, effort):
        self.header, self.name, self.position, self.velocity, self.effort = header, name, position, velocity, effort


class _SkinForces:
    """tactic_msgs/msg/SkinForces as decoded by :func:`_fast_vector`."""

    __slots__ = ("header", "name", "force", "status")

    def __init__(self, header, name, force, status):
        self.header, self.name, self.force, self.status = header, name, force, status


def _fast_vector(schema: str, data: bytes, names_cache: dict):
    """Decode a JointState / SkinForces message's CDR (little-endian) with one struct call per field: the
    generic decoder reads them value by value, and a session holds hundreds of thousands. Follows the
    reader's alignment rules (8-byte values aligned to 8 after the encapsulation header, arrays aligned only
    when not empty). Returns None when the message is not one it handles or does not parse to its exact
    length (the generic decoder then decodes it). ``names_cache`` maps the bytes of a name list to the
    list, which is the same in every message of a stream."""
    if data[:2] != b"\x00\x01" or schema not in (schemas.JOINT_STATE, schemas.SKIN_FORCES):
        return None
    try:
        u32 = _U32.unpack_from
        sec, nsec, n = struct.unpack_from("<iII", data, 4)
        pos = 16 + n  # past the frame_id string
        frame_id = bytes(data[16:16 + max(n - 1, 0)]).decode()  # the length counts the terminating NUL
        pos += -(pos - 4) % 4
        count = u32(data, pos)[0]
        start = pos
        pos += 4
        for _ in range(count):
            pos += -(pos - 4) % 4
            pos += 4 + u32(data, pos)[0]
        key = bytes(data[start:pos])
        names = names_cache.get(key)
        if names is None:
            names = names_cache[key] = _string_list(data, start + 4, count)
        arrays = []
        kinds = ("d", "d", "d") if schema == schemas.JOINT_STATE else ("f", "B")
        for kind in kinds:
            pos += -(pos - 4) % 4
            count = u32(data, pos)[0]
            pos += 4
            size = struct.calcsize(kind)
            if count:
                pos += -(pos - 4) % size
            arrays.append(struct.unpack_from(f"<{count}{kind}", data, pos) if kind != "B" else bytes(data[pos:pos + count]))
            pos += count * size
        if pos != len(data):
            return None
    except (struct.error, UnicodeDecodeError):
        return None
    header = _Header(_Stamp(sec, nsec), frame_id)
    if schema == schemas.JOINT_STATE:
        return _JointState(header, names, *arrays)
    return _SkinForces(header, names, *arrays)


_U32 = struct.Struct("<I")


def _string_list(data: bytes, pos: int, count: int) -> list[str]:
    out = []
    for _ in range(count):
        pos += -(pos - 4) % 4
        n = _U32.unpack_from(data, pos)[0]
        out.append(bytes(data[pos + 4:pos + 4 + max(n - 1, 0)]).decode())
        pos += 4 + n
    return out


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _records(path: Path):
    """Yield records; on a cut or corrupt tail return what precedes it and the reason."""
    try:
        reader = StreamReader(str(path), validate_crcs=True)
        for rec in reader.records:
            yield rec, ""
    except CRCValidationError as exc:
        yield None, f"corrupt data ({exc})"
    except (McapError, EOFError, ValueError, OSError, RuntimeError) as exc:
        text = str(exc) or type(exc).__name__
        if "magic" in text.lower():
            raise RawSessionError(path, f"not an MCAP file ({text})") from None
        yield None, f"truncated ({type(exc).__name__}: {text})"
    except Exception as exc:  # zstd/struct errors of a half-written chunk
        yield None, f"truncated or corrupt ({type(exc).__name__}: {exc})"


def read_session(path: str | Path, topics: TopicMap | None = None, roles: tuple[str, ...] | None = None) -> RawSession:
    """Read one MCAP into streams by role. ``roles`` limits which image roles are kept (None = all)."""
    path = Path(path)
    topics = topics or TopicMap()
    if not path.is_file():
        raise RawSessionError(path, "no such file")
    if path.stat().st_size < 8:
        raise RawSessionError(path, "not an MCAP file (shorter than its magic)")
    by_topic = topics.roles_by_topic()
    schemas_by_id: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    factory = DecoderFactory()
    names_cache: dict[bytes, list[str]] = {}
    raw: dict[str, list] = {}
    meta: dict[str, dict[str, str]] = {}
    footer = False
    truncation = ""
    n_messages = 0
    for rec, problem in _records(path):
        if rec is None:
            truncation = problem
            break
        if isinstance(rec, Schema):
            schemas_by_id[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is None:
                continue
            role = by_topic.get(ch.topic)
            n_messages += 1
            if role is None or (roles is not None and role not in roles):
                continue
            schema = schemas_by_id.get(ch.schema_id)
            if ch.message_encoding == "cdr" and schema is not None:  # the common messages without the generic decoder
                if schema.name in (schemas.IMAGE, schemas.COMPRESSED_IMAGE):
                    msg = _fast_image(schema.name, rec.data) if role in ("rgb", "depth") else None
                else:
                    msg = _fast_vector(schema.name, rec.data, names_cache)
                if msg is not None:
                    raw.setdefault(role, []).append((rec.log_time, schema.name, msg))
                    continue
            decoder = factory.decoder_for(ch.message_encoding, schema)
            if decoder is None:
                raise RawSessionError(path, f"topic {ch.topic}: cannot decode encoding {ch.message_encoding!r}")
            raw.setdefault(role, []).append((rec.log_time, schema.name, decoder(rec.data)))
        elif isinstance(rec, Metadata):
            meta[rec.name] = dict(rec.metadata)
        elif isinstance(rec, Footer):
            footer = True
    if n_messages == 0 and truncation:
        raise RawSessionError(path, f"no readable messages: {truncation}")
    topics_seen = {ch.topic: schemas_by_id[ch.schema_id].name if ch.schema_id in schemas_by_id else "" for ch in channels.values()}
    episode = None
    if METADATA_START in meta:
        try:
            episode = EpisodeInfo.from_metadata(meta[METADATA_START], meta.get(METADATA_END))
        except (ValueError, TypeError) as exc:
            raise RawSessionError(path, f"bad episode metadata: {exc}") from None
    complete = footer and (episode is None or METADATA_END in meta)
    if not truncation and not complete:
        truncation = "no footer or episode end record (the recording was interrupted)"
    session = RawSession(path, episode, {}, None, None, None, complete, "" if complete else truncation, topics_seen)
    _fill_streams(session, raw, topics)
    return session


def read_stamps(path: str | Path, topics: TopicMap | None = None) -> dict[str, np.ndarray]:
    """Log times (ns, sorted) of every message per role, without decoding them: cheap on a long session
    (timing figures of a 10-minute recording without holding its images)."""
    path = Path(path)
    topics = topics or TopicMap()
    by_topic = topics.roles_by_topic()
    channels: dict[int, str] = {}
    out: dict[str, list[int]] = {}
    for rec, problem in _records(path):
        if rec is None:
            log.warning("%s: %s", path, problem)
            break
        if isinstance(rec, Channel):
            channels[rec.id] = by_topic.get(rec.topic)
        elif isinstance(rec, Message) and channels.get(rec.channel_id):
            out.setdefault(channels[rec.channel_id], []).append(rec.log_time)
    return {role: np.sort(np.asarray(v, np.int64)) for role, v in out.items()}


def _fill_streams(session: RawSession, raw: dict[str, list], topics: TopicMap) -> None:
    for role, items in raw.items():
        items.sort(key=lambda it: it[0])
        topic = topics.topic(role)
        if role in ("rgb", "depth"):
            stamps = np.array([_ns(m.header.stamp) for _, _, m in items], np.int64)
            session.streams[role] = ImageStream(role, topic, stamps, [m for _, _, m in items], topics.depth_unit_m,
                                                str(session.path))
        elif role in ("rgb_info", "depth_info"):
            m = items[0][2]
            if role == "rgb_info" or session.K is None:
                session.K = np.asarray(m.k, float).reshape(3, 3)
                session.image_size = (int(m.width), int(m.height))
        elif role == "tf_static":
            session.extrinsics = _extrinsic([m for _, _, m in items], topics)
        elif role in ("joints", "exo", "action"):
            session.streams[role] = _joint_stream(session.path, role, topic, items, topics)
        elif role == "tactile":
            stamps = np.array([_ns(m.header.stamp) for _, _, m in items], np.int64)
            values = np.array([list(m.force) for _, _, m in items], np.float64)
            status = np.array([list(bytes(m.status)) for _, _, m in items], np.uint8)
            session.streams[role] = VectorStream(role, topic, stamps, values, list(items[0][2].name), {"status": status})
    for role, s in list(session.streams.items()):
        if len(s) > 1 and np.any(np.diff(s.stamps) <= 0):
            dup = int(np.sum(np.diff(s.stamps) <= 0))
            log.warning("%s: %s has %d repeated timestamps; keeping the first of each", session.path, role, dup)
            keep = np.concatenate([[True], np.diff(s.stamps) > 0])
            _select(s, keep)


def _select(s, keep: np.ndarray) -> None:
    s.stamps = s.stamps[keep]
    if isinstance(s, ImageStream):
        s.messages = [m for m, k in zip(s.messages, keep) if k]
    else:
        s.values = s.values[keep]
        s.extra = {k: v[keep] for k, v in s.extra.items()}


def _joint_stream(path: Path, role: str, topic: str, items: list, topics: TopicMap) -> VectorStream:
    first = items[0][2]
    names = list(first.name)
    wanted = [n for n in topics.joint_names if n in names] if topics.joint_names else names[:7]
    if topics.joint_names and len(wanted) != len(topics.joint_names):
        missing = [n for n in topics.joint_names if n not in names]
        raise RawSessionError(path, f"{topic}: joints {missing} not in JointState names {names}")
    idx = [names.index(n) for n in wanted] if names else list(range(7))
    field_name = "velocity" if role == "action" else "position"

    def column(msg, attr):
        v = list(getattr(msg, attr))
        if not v:
            return [np.nan] * len(idx)
        return [v[i] for i in idx]

    stamps = np.array([_ns(m.header.stamp) for _, _, m in items], np.int64)
    values = np.array([column(m, field_name) for _, _, m in items], np.float64)
    extra = {}
    if role == "joints":
        extra["velocity"] = np.array([column(m, "velocity") for _, _, m in items], np.float64)
        extra["effort"] = np.array([column(m, "effort") for _, _, m in items], np.float64)
    if role == "exo" and "trigger" in names:
        t = names.index("trigger")
        extra["trigger"] = np.array([m.position[t] for _, _, m in items], np.float64)
    return VectorStream(role, topic, stamps, values, wanted, extra)


def _extrinsic(msgs: list, topics: TopicMap) -> np.ndarray | None:
    from scipy.spatial.transform import Rotation

    for msg in msgs:
        for tr in msg.transforms:
            if tr.child_frame_id == topics.camera_frame:
                T = np.eye(4)
                q = tr.transform.rotation
                T[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
                t = tr.transform.translation
                T[:3, 3] = [t.x, t.y, t.z]
                return T
    return None


def list_sessions(directory: str | Path) -> list[Path]:
    """Raw session files of a directory (ours: episode_*.mcap; also any *.mcap of a ROS 2 bag), sorted."""
    directory = Path(directory)
    if directory.is_file():
        return [directory]
    if not directory.is_dir():
        raise RawSessionError(directory, "no such raw session directory")
    return sorted(p for p in directory.rglob("*.mcap") if not p.name.endswith(".recovered.mcap"))


def recover(path: str | Path, out: str | Path | None = None) -> Path:
    """Copy the readable part of an interrupted session into a new finalised MCAP (the original is kept).

    Returns the new file ``<stem>.recovered.mcap``. Its episode end record says ``recovered`` and why.
    """
    from mcap.writer import Writer

    path = Path(path)
    out = Path(out) if out else path.with_name(path.stem + ".recovered.mcap")
    if out.exists():
        raise RawSessionError(out, "already exists; raw sessions are never overwritten")
    schemas_seen: dict[int, int] = {}
    channels_seen: dict[int, int] = {}
    channels: dict[int, Channel] = {}
    metadata: list[Metadata] = []
    reason = ""
    with open(out, "xb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="tactic recover")
        for rec, problem in _records(path):
            if rec is None:
                reason = problem
                break
            if isinstance(rec, Schema):
                schemas_seen[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
                channels_seen[rec.id] = w.register_channel(rec.topic, rec.message_encoding,
                                                           schemas_seen.get(rec.schema_id, 0), dict(rec.metadata))
            elif isinstance(rec, Message) and rec.channel_id in channels_seen:
                w.add_message(channels_seen[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
            elif isinstance(rec, Metadata):
                metadata.append(rec)
                w.add_metadata(rec.name, dict(rec.metadata))
        if not any(m.name == METADATA_END for m in metadata):
            w.add_metadata(METADATA_END, {"success": "null", "recovered": "true",
                                          "notes": f"recovered from {path.name}: {reason or 'no footer'}"})
        w.finish()
    log.info("recovered %s -> %s (%s)", path, out, reason or "no footer")
    return out


# Names a topic map's roles decode with (documentation for users writing their own maps).
ROLE_SCHEMAS = {
    "rgb": (schemas.COMPRESSED_IMAGE, schemas.IMAGE),
    "depth": (schemas.IMAGE, schemas.COMPRESSED_IMAGE),
    "rgb_info": (schemas.CAMERA_INFO,),
    "depth_info": (schemas.CAMERA_INFO,),
    "joints": (schemas.JOINT_STATE,),
    "exo": (schemas.JOINT_STATE,),
    "action": (schemas.JOINT_STATE,),
    "tactile": (schemas.SKIN_FORCES,),
    "tf_static": (schemas.TF_MESSAGE,),
}
