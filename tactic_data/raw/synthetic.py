"""Synthetic raw sessions with known content (benchmarks and tests of sync and build; no simulator needed).

Each colour frame shows its sample index as a row of black/white blocks (robust to lossy video), each
depth frame a flat 1.000 m plane with the index as 1.0/1.5 m blocks in its top band; joints follow
known smooth functions of time, so every synchronised value can be checked against the raw log.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactic_data.raw.episode import EpisodeInfo
from tactic_data.raw.writer import SessionWriter

CODE_BITS = 12  # index bits drawn in each image
BAND = 0.25  # fraction of the image height used by the code band


@dataclass
class SyntheticStreams:
    seconds: float = 3.0  # episode length
    camera_hz: float = 60.0
    joints_hz: float = 100.0
    skin_hz: float = 100.0
    exo_hz: float = 100.0
    action_hz: float = 40.0
    width: int = 320
    height: int = 240
    jitter_ms: float = 1.0  # uniform timestamp jitter of every stream
    t0_ns: int = 1_000_000_000  # first sample time
    drop_camera_after_s: float = -1.0  # > 0: a camera gap of ``gap_ms`` starts here
    gap_ms: float = 0.0
    seed: int = 0


def code_image(index: int, width: int, height: int) -> np.ndarray:
    """Boolean (H, W) mask of the index code band (bit b of index → block b white)."""
    mask = np.zeros((height, width), bool)
    band = int(height * BAND)
    bw = width // CODE_BITS
    for b in range(CODE_BITS):
        if (index >> b) & 1:
            mask[:band, b * bw:(b + 1) * bw] = True
    return mask


def read_code(img: np.ndarray, threshold: float) -> int:
    """Inverse of :func:`code_image` on a decoded frame (grey or depth values; block centres are sampled)."""
    h, w = img.shape[:2]
    band, bw = int(h * BAND), w // CODE_BITS
    plane = img if img.ndim == 2 else img.mean(axis=2)
    value = 0
    for b in range(CODE_BITS):
        block = plane[band // 4: 3 * band // 4, b * bw + bw // 4: (b + 1) * bw - bw // 4]
        if float(np.median(block)) > threshold:
            value |= 1 << b
    return value


def joint_positions(t_s: np.ndarray) -> np.ndarray:
    """Known joint trajectory (rad) at times ``t_s`` (s): (n, 7)."""
    j = np.arange(7)
    return 0.3 * np.sin(2 * np.pi * (0.2 + 0.05 * j) * t_s[:, None] + j)


def joint_velocities(t_s: np.ndarray) -> np.ndarray:
    j = np.arange(7)
    w = 2 * np.pi * (0.2 + 0.05 * j)
    return 0.3 * w * np.cos(w * t_s[:, None] + j)


def _stamps(rng, t0: int, seconds: float, hz: float, jitter_ms: float) -> np.ndarray:
    n = int(seconds * hz) + 1
    base = t0 + np.rint(np.arange(n) * 1e9 / hz).astype(np.int64)
    jit = np.rint(rng.uniform(-jitter_ms, jitter_ms, n) * 1e6).astype(np.int64) if jitter_ms > 0 else 0
    st = np.sort(base + jit)
    st[0] = t0
    return st


def write_synthetic_session(path: str | Path, spec: SyntheticStreams | None = None,
                            episode: EpisodeInfo | None = None, close: bool = True) -> SessionWriter:
    """Write a session to ``path``; returns the writer (closed unless ``close=False``)."""
    spec = spec or SyntheticStreams()
    rng = np.random.default_rng(spec.seed)
    episode = episode or EpisodeInfo(task="3d_maze", play="expert", operator="synthetic", seed=spec.seed)
    w = SessionWriter(path, episode)
    K = np.array([[0.9 * spec.width, 0, spec.width / 2], [0, 0.9 * spec.width, spec.height / 2], [0, 0, 1]])
    w.write_camera_info(spec.t0_ns, K, spec.width, spec.height)
    T = np.eye(4)
    T[:3, 3] = [1.2, 0.0, 0.9]
    w.write_static_tf(spec.t0_ns, T)
    events = []
    cam = _stamps(rng, spec.t0_ns, spec.seconds, spec.camera_hz, spec.jitter_ms)
    if spec.drop_camera_after_s > 0:
        a = spec.t0_ns + spec.drop_camera_after_s * 1e9
        cam = cam[(cam < a) | (cam >= a + spec.gap_ms * 1e6)]
    events += [(int(t), "camera", i) for i, t in enumerate(cam)]
    for name, hz in (("joints", spec.joints_hz), ("skin", spec.skin_hz), ("exo", spec.exo_hz), ("action", spec.action_hz)):
        events += [(int(t), name, i) for i, t in enumerate(_stamps(rng, spec.t0_ns, spec.seconds, hz, spec.jitter_ms))]
    events.sort()
    yy, xx = np.mgrid[: spec.height, : spec.width]
    texture = ((xx * 3 + yy * 2) % 256).astype(np.uint8)
    for t, name, i in events:
        ts = (t - spec.t0_ns) * 1e-9
        if name == "camera":
            code = code_image(i, spec.width, spec.height)
            grey = np.where(code, 240, 16).astype(np.uint8)
            grey[int(spec.height * BAND):] = texture[int(spec.height * BAND):]
            w.write_rgb(t, np.repeat(grey[..., None], 3, axis=2))
            depth = np.full((spec.height, spec.width), 1000, np.uint16)
            depth[code] = 1500
            w.write_depth(t, depth)
        elif name == "joints":
            tt = np.array([ts])
            w.write_joints(t, joint_positions(tt)[0], joint_velocities(tt)[0], np.zeros(7))
        elif name == "skin":
            w.write_tactile(t, 5.0 + 5.0 * np.sin(ts + np.arange(22)))
        elif name == "exo":
            w.write_exo(t, joint_positions(np.array([ts]))[0], 1.0)
        else:
            w.write_action(t, np.full(7, 0.01 * i))
    if close:
        w.close(success=True)
    return w
