"""Write the Gen3 + skin URDF from :mod:`tactic_data.robot.gen3` (the source of truth)."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
from scipy.spatial.transform import Rotation

from tactic_data.robot import gen3
from tactic_data.robot.skin import PAD_SIZE, TAXELS


def _fmt(v) -> str:
    return " ".join(repr(round(float(x), 17)) for x in np.ravel(v))


def rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)); exact at gimbal lock (roll absorbs yaw)."""
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if np.hypot(R[0, 0], R[1, 0]) < 1e-12:
        return np.array([np.arctan2(-R[1, 2], R[1, 1]), pitch, 0.0])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def _origin(parent: ET.Element, T: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(T[:3, 3]), rpy=_fmt(rpy_from_matrix(T[:3, :3])))


def _cylinder_between(parent: ET.Element, tag: str, a: np.ndarray, b: np.ndarray, radius: float) -> None:
    """A URDF cylinder (z-aligned primitive) placed between a and b, plus spheres at the ends (a capsule)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
    rot, _ = Rotation.align_vectors([z], [[0.0, 0.0, 1.0]])
    el = ET.SubElement(parent, tag)
    _origin(el, gen3.homogeneous(rot.as_matrix(), 0.5 * (a + b)))
    ET.SubElement(ET.SubElement(el, "geometry"), "cylinder", radius=f"{radius:.6g}", length=f"{max(length, 1e-4):.6g}")
    if tag == "collision":
        for end in (a, b):
            cap = ET.SubElement(parent, tag)
            _origin(cap, gen3.homogeneous(np.eye(3), end))
            ET.SubElement(ET.SubElement(cap, "geometry"), "sphere", radius=f"{radius:.6g}")


def urdf_string() -> str:
    robot = ET.Element("robot", name="kinova_gen3_tactic")
    caps = {c.link: c for c in gen3.capsules()}
    inert = {i.link: i for i in gen3.inertials()}
    for name in gen3.LINK_NAMES:
        link = ET.SubElement(robot, "link", name=name)
        i = inert[name]
        el = ET.SubElement(link, "inertial")
        _origin(el, gen3.homogeneous(np.eye(3), i.com))
        ET.SubElement(el, "mass", value=f"{i.mass:.6g}")
        I = i.inertia
        ET.SubElement(
            el, "inertia", ixx=f"{I[0,0]:.8g}", ixy=f"{I[0,1]:.8g}", ixz=f"{I[0,2]:.8g}",
            iyy=f"{I[1,1]:.8g}", iyz=f"{I[1,2]:.8g}", izz=f"{I[2,2]:.8g}",
        )
        c = caps[name]
        _cylinder_between(link, "visual", c.a, c.b, c.radius)
        _cylinder_between(link, "collision", c.a, c.b, c.radius)

    lower, upper = gen3.position_limits(soft_continuous=True)
    for j, origin in enumerate(gen3.joint_origins()):
        joint = ET.SubElement(robot, "joint", name=gen3.JOINT_NAMES[j], type="revolute")
        _origin(joint, origin)
        ET.SubElement(joint, "parent", link=gen3.LINK_NAMES[j])
        ET.SubElement(joint, "child", link=gen3.LINK_NAMES[j + 1])
        ET.SubElement(joint, "axis", xyz="0 0 1")
        ET.SubElement(
            joint, "limit", lower=_fmt(lower[j]), upper=_fmt(upper[j]),
            velocity=f"{gen3.VELOCITY_LIMIT[j]:.6g}", effort=f"{gen3.EFFORT_LIMIT[j]:.6g}",
        )

    ET.SubElement(robot, "link", name=gen3.TOOL_FRAME)
    tj = ET.SubElement(robot, "joint", name="tool_joint", type="fixed")
    _origin(tj, gen3.tool_origin())
    ET.SubElement(tj, "parent", link=gen3.LINK_NAMES[-1])
    ET.SubElement(tj, "child", link=gen3.TOOL_FRAME)

    for t in TAXELS:
        link = ET.SubElement(robot, "link", name=t.frame)
        vis = ET.SubElement(link, "visual")
        _origin(vis, np.eye(4))
        ET.SubElement(ET.SubElement(vis, "geometry"), "box", size=f"{PAD_SIZE} {PAD_SIZE} 0.002")
        joint = ET.SubElement(robot, "joint", name=f"{t.frame}_joint", type="fixed")
        _origin(joint, gen3.homogeneous(t.rotation, t.position))
        ET.SubElement(joint, "parent", link=t.link)
        ET.SubElement(joint, "child", link=t.frame)

    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def _cache_dir() -> Path:
    root = os.environ.get("TACTIC_CACHE") or os.environ.get("XDG_CACHE_HOME")
    base = Path(root) if root else Path.home() / ".cache"
    path = base / "tactic" if not os.environ.get("TACTIC_CACHE") else base
    try:
        path.mkdir(parents=True, exist_ok=True)
        return path
    except OSError:
        return Path(tempfile.gettempdir())


def gen3_urdf_path() -> Path:
    """Path of the generated URDF (written once per content hash into the user cache)."""
    text = urdf_string()
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = _cache_dir() / f"gen3_tactic_{digest}.urdf"
    if not path.exists():
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(text)
        os.replace(tmp, path)  # atomic: concurrent writers never leave a half-written file
    return path
