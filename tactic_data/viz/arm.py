"""Draw the Gen3 (collision capsules), its tool frame and the 22 pads with normals in rerun."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
from scipy.spatial.transform import Rotation

from tactic_data.robot import TAXELS, gen3
from tactic_data.robot.kinematics import KinematicsResult
from tactic_data.robot.skin import PAD_SIZE


def open_recording(path: str | Path, application_id: str = "tactic") -> rr.RecordingStream:
    """A recording stream that writes to ``path`` (parents created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id)
    rec.save(str(path))
    return rec


def force_colors(forces: np.ndarray | None, f_max: float = 30.0) -> np.ndarray:
    """Per-pad RGBA: grey when unloaded, yellow to red with force (saturating at ``f_max`` N)."""
    n = len(TAXELS)
    if forces is None:
        return np.tile(np.array([150, 150, 150, 255], dtype=np.uint8), (n, 1))
    a = np.clip(np.asarray(forces, dtype=float) / f_max, 0.0, 1.0)
    rgb = np.stack([np.full(n, 255.0), 220.0 * (1 - a), 40.0 * (1 - a)], axis=1)
    rgb[a <= 0.02] = 150
    return np.concatenate([rgb, np.full((n, 1), 255.0)], axis=1).astype(np.uint8)


def _z_to(v: np.ndarray) -> np.ndarray:
    """Quaternion (xyzw) rotating +z onto v."""
    v = v / max(np.linalg.norm(v), 1e-12)
    rot, _ = Rotation.align_vectors([v], [[0.0, 0.0, 1.0]])
    return rot.as_quat()


def log_arm(rec: rr.RecordingStream, kin: KinematicsResult, forces: np.ndarray | None = None,
            path: str = "world/robot") -> None:
    """Log one configuration: capsules, tool frame axes, pad boxes coloured by force, pad normals."""
    link_poses = np.asarray(kin.link_poses)
    starts, lengths, quats, radii = [], [], [], []
    for cap in gen3.capsules():
        T = link_poses[gen3.LINK_NAMES.index(cap.link)]
        a = T[:3, :3] @ cap.a + T[:3, 3]
        b = T[:3, :3] @ cap.b + T[:3, 3]
        starts.append(a)
        lengths.append(float(np.linalg.norm(b - a)))
        quats.append(_z_to(b - a))
        radii.append(cap.radius)
    rec.log(f"{path}/links", rr.Capsules3D(lengths=lengths, radii=radii, translations=starts, quaternions=quats,
                                          colors=[[90, 110, 140, 120]] * len(starts)))
    tool = np.asarray(kin.tool_pose)
    rec.log(f"{path}/tool_frame", rr.Arrows3D(origins=[tool[:3, 3]] * 3, vectors=(tool[:3, :3].T * 0.08),
                                              colors=[[255, 0, 0], [0, 255, 0], [0, 0, 255]]))
    pos, nrm = np.asarray(kin.taxel_positions), np.asarray(kin.taxel_normals)
    pad_quats = []
    for t, k in zip(TAXELS, range(len(TAXELS))):
        R_link = link_poses[gen3.LINK_NAMES.index(t.link)][:3, :3]
        pad_quats.append(Rotation.from_matrix(R_link @ t.rotation).as_quat())
    colors = force_colors(forces)
    labels = [t.name for t in TAXELS]
    rec.log(f"{path}/taxels", rr.Boxes3D(centers=pos, half_sizes=[[PAD_SIZE / 2, PAD_SIZE / 2, 0.002]] * len(pos),
                                         quaternions=pad_quats, colors=colors, labels=labels, show_labels=False))
    rec.log(f"{path}/taxel_normals", rr.Arrows3D(origins=pos, vectors=nrm * 0.05, colors=colors))
