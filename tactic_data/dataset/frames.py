"""One raw session → synchronised 40 Hz frames (dicts of dataset features), decoded lazily per tick."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import cv2
import numpy as np

from tactic_data.dataset import features as F
from tactic_data.raw import RawSession, RawSessionError, TopicMap, read_session
from tactic_data.sync import SyncConfig, SyncRefused, SyncResult, synchronise

DIMS = {"joints": 2 * len(F.JOINT_NAMES), "tactile": len(F.PAD_NAMES), "exo": len(F.JOINT_NAMES),
        "action": len(F.JOINT_NAMES)}


@dataclass
class EpisodeFrames:
    session: RawSession
    sync: SyncResult
    size: tuple[int, int]  # (width, height) of the dataset images
    K: np.ndarray | None  # intrinsics scaled to ``size``

    def __len__(self) -> int:
        return len(self.sync.ticks_ns)

    def __iter__(self) -> Iterator[dict]:
        rgb, depth = self.session.stream("rgb"), self.session.stream("depth")
        pr, pd = self.sync.picks["rgb"], self.sync.picks["depth"]
        v = self.sync.values
        n = len(F.JOINT_NAMES)
        cache: dict = {}
        for k in range(len(self)):
            yield {
                F.RGB: self._image(rgb, int(pr[k]), cache, cv2.INTER_AREA),
                F.DEPTH: self._image(depth, int(pd[k]), cache, cv2.INTER_NEAREST)[..., None],
                F.STATE: v["joints"][k, :n].astype(np.float32),
                F.VELOCITY: v["joints"][k, n:].astype(np.float32),
                F.TACTILE: v["tactile"][k].astype(np.float32),
                F.EXO: v["exo"][k].astype(np.float32),
                F.ACTION: v["action"][k].astype(np.float32),
            }

    def _image(self, stream, i: int, cache: dict, interp: int) -> np.ndarray:
        key = (stream.role, i)
        if key not in cache:
            cache.clear() if len(cache) > 8 else None
            img = stream.frame(i)
            if (img.shape[1], img.shape[0]) != self.size:
                img = cv2.resize(img, self.size, interpolation=interp)
            cache[key] = img
        return cache[key]


def _check_dims(session: RawSession, role: str, values: np.ndarray, want: int) -> None:
    if values.shape[1] != want:
        raise RawSessionError(session.path, f"stream '{role}' has {values.shape[1]} values per sample, expected {want}")


def synchronise_session(session: RawSession, cfg: SyncConfig, size: tuple[int, int] | None) -> EpisodeFrames:
    """Apply the sync rules to a session; ``size`` (width, height) or None for the camera's own."""
    stamps, vectors = {}, {}
    for role in ("rgb", "depth"):
        if role in session.streams:
            stamps[role] = session.streams[role].stamps
    n = len(F.JOINT_NAMES)
    if "joints" in session.streams:
        j = session.streams["joints"]
        _check_dims(session, "joints", j.values, n)
        vel = j.extra.get("velocity")
        if vel is None or np.isnan(vel).any():  # a bag without velocities: differentiate positions
            t = j.stamps.astype(np.float64) * 1e-9
            vel = np.gradient(j.values, t, axis=0) if len(t) > 1 else np.zeros_like(j.values)
        stamps["joints"], vectors["joints"] = j.stamps, np.concatenate([j.values, vel], axis=1)
    for role, want in (("tactile", len(F.PAD_NAMES)), ("exo", n), ("action", n)):
        if role in session.streams:
            s = session.streams[role]
            _check_dims(session, role, s.values, want)
            stamps[role], vectors[role] = s.stamps, np.nan_to_num(s.values)
    result = synchronise(stamps, vectors, cfg, source=str(session.path), dims=DIMS)
    first = session.stream("rgb").frame(int(result.picks["rgb"][0]))
    native = (first.shape[1], first.shape[0])
    size = tuple(size) if size else native
    K = None
    if session.K is not None:
        K = session.K.copy()
        sx, sy = size[0] / native[0], size[1] / native[1]
        K[0] *= sx
        K[1] *= sy
    return EpisodeFrames(session, result, size, K)


TRUNCATED = ("skip", "recover", "fail")


def load_session_frames(path, topics: TopicMap, sync: SyncConfig, truncated: str,
                        size: tuple[int, int] | None) -> tuple[RawSession, EpisodeFrames]:
    """Read and synchronise one raw session: (session, frames). An interrupted session (no footer) is refused
    (``truncated=skip``, a SyncRefused saying how to use it), used as far as it reads (``recover``) or an error
    (``fail``); a session the sync rules refuse raises SyncRefused with the reasons."""
    session = read_session(path, topics)
    if not session.complete:
        if truncated == "fail":
            raise RawSessionError(path, f"incomplete session: {session.truncation}")
        if truncated == "skip":
            raise SyncRefused(str(path), [f"incomplete session ({session.truncation}); "
                                          "build with truncated=recover to use its readable part"])
    return session, synchronise_session(session, sync, size)
