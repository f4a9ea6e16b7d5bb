"""The Kinova Gen3 7-DoF: the one source of truth for its kinematics, limits, geometry and inertia.

Everything else (the URDF for Pinocchio, the MJCF for MuJoCo, the torch kinematics, the collision
capsules used for self-collision labels) is generated from the tables in this module.

Kinematics follow Kinova's classical DH table (Gen3 user guide, "Classical DH parameters", 7-DoF):
``T = prod_i Rz(theta_i + q_i) Tz(d_i) Rx(alpha_i)`` with a_i = 0 for every row. Row 0 is the fixed
base-to-frame-0 transform, rows 1..7 are the joints and the last row goes to the tool flange (the
interface module). At q = 0 the arm points straight up and the flange sits at (0, -0.0246, 1.1873) m.

Frames. Link ``i``'s frame is the joint frame of ``joint_i`` *after* its rotation, so every joint turns
about its own local z axis (what URDF and MJCF expect). The fixed part of each DH row goes into the
origin of the next joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

N_JOINTS = 7

#: Link names (Kinova's naming), base first, then the link each joint_i moves.
LINK_NAMES: tuple[str, ...] = (
    "base_link",
    "shoulder_link",
    "half_arm_1_link",
    "half_arm_2_link",
    "forearm_link",
    "spherical_wrist_1_link",
    "spherical_wrist_2_link",
    "bracelet_link",
)
JOINT_NAMES: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, N_JOINTS + 1))
TOOL_FRAME = "tool_frame"

# Kinova Gen3 7-DoF classical DH (user guide): rows base->0, joint 1..7 (last row ends at the flange).
DH_ALPHA = (math.pi, math.pi / 2, math.pi / 2, math.pi / 2, math.pi / 2, math.pi / 2, math.pi / 2, math.pi)
DH_D = (
    0.0,
    -(0.1564 + 0.1284),
    -(0.0054 + 0.0064),
    -(0.2104 + 0.2104),
    -(0.0064 + 0.0064),
    -(0.2084 + 0.1059),
    0.0,
    -(0.1059 + 0.0615),
)
DH_THETA_OFFSET = (0.0, 0.0, math.pi, math.pi, math.pi, math.pi, math.pi, math.pi)

#: Flange position at q = 0 implied by the DH table (base frame, metres).
FLANGE_AT_ZERO = np.array([0.0, -(0.0054 + 0.0064 + 0.0064 + 0.0064), 0.1564 + 0.1284 + 0.4208 + 0.3143 + 0.1674])

# Limits (URDF V12 values). Continuous joints (1, 3, 5, 7) have no hard position limit; the controller
# keeps them within the soft range +-2*pi, which is also what the URDF states for them.
CONTINUOUS = (True, False, True, False, True, False, True)
HARD_POSITION_LIMIT = (math.inf, 2.41, math.inf, 2.66, math.inf, 2.23, math.inf)
SOFT_CONTINUOUS_LIMIT = 2.0 * math.pi
VELOCITY_LIMIT = (1.3963, 1.3963, 1.3963, 1.3963, 1.2218, 1.2218, 1.2218)
EFFORT_LIMIT = (39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0)


def position_limits(soft_continuous: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) joint limits in rad. Continuous joints get +-2*pi (soft) or +-inf."""
    upper = np.array(
        [SOFT_CONTINUOUS_LIMIT if (c and soft_continuous) else lim for c, lim in zip(CONTINUOUS, HARD_POSITION_LIMIT)]
    )
    return -upper, upper


def velocity_limits() -> np.ndarray:
    return np.array(VELOCITY_LIMIT)


def effort_limits() -> np.ndarray:
    return np.array(EFFORT_LIMIT)


# ----------------------------------------------------------------------------------------------------
# Elementary transforms (numpy, float64)


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def homogeneous(rotation: np.ndarray, translation) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


def _dh_fixed(row: int) -> np.ndarray:
    """The constant part Tz(d) Rx(alpha) of DH row ``row``."""
    return homogeneous(rot_x(DH_ALPHA[row]), [0.0, 0.0, DH_D[row]])


def joint_origins() -> list[np.ndarray]:
    """Fixed 4x4 transform parent-link-frame -> joint frame (before rotation) for joint_1..joint_7."""
    origins = []
    for j in range(1, N_JOINTS + 1):
        # Fixed part of the previous row, then this joint's constant angle offset.
        origins.append(_dh_fixed(j - 1) @ homogeneous(rot_z(DH_THETA_OFFSET[j]), [0, 0, 0]))
    return origins


def tool_origin() -> np.ndarray:
    """Fixed 4x4 transform bracelet_link -> tool_frame (the flange)."""
    return _dh_fixed(N_JOINTS)


def link_poses_at(q: np.ndarray) -> list[np.ndarray]:
    """World poses of the 8 links (base first) at one configuration; a reference used to build geometry."""
    poses = [np.eye(4)]
    for origin, qi in zip(joint_origins(), q):
        poses.append(poses[-1] @ origin @ homogeneous(rot_z(float(qi)), [0, 0, 0]))
    return poses


# ----------------------------------------------------------------------------------------------------
# Geometry. Described at q = 0 (arm straight up, every segment vertical), then expressed in link frames.


@dataclass(frozen=True)
class Segment:
    """A physical part of a link at q = 0: a vertical stretch of the arm between two heights."""

    link: str
    z0: float  # bottom height (m, base frame, q = 0)
    z1: float  # top height
    y: float  # lateral offset of the axis at q = 0
    radius: float  # m
    mass: float  # kg (Kinova's published link masses)


# Heights from Kinova's drawings: base 0.1564, shoulder 0.1284, half arms 0.2104 each, forearm 0.2084,
# wrists 0.1059 each, bracelet to the flange 0.0615. Axis offsets follow the DH table.
_Z = np.cumsum([0.0, 0.1564, 0.1284, 0.2104, 0.2104, 0.2084, 0.1059, 0.1059, 0.0615])
SEGMENTS: tuple[Segment, ...] = (
    Segment("base_link", _Z[0], _Z[1], 0.0, 0.055, 1.697),
    Segment("shoulder_link", _Z[1], _Z[2], 0.0, 0.055, 1.377),
    Segment("half_arm_1_link", _Z[2], _Z[3], -0.0118, 0.055, 1.164),
    Segment("half_arm_2_link", _Z[3], _Z[4], -0.0118, 0.055, 1.164),
    Segment("forearm_link", _Z[4], _Z[5], -0.0246, 0.045, 0.930),
    Segment("spherical_wrist_1_link", _Z[5], _Z[6], -0.0246, 0.040, 0.678),
    Segment("spherical_wrist_2_link", _Z[6], _Z[7], -0.0246, 0.040, 0.678),
    Segment("bracelet_link", _Z[7], _Z[8], -0.0246, 0.040, 0.500),
)


@dataclass(frozen=True)
class Capsule:
    """A collision capsule in its link's frame: the segment from ``a`` to ``b`` swept by ``radius``."""

    link: str
    a: np.ndarray
    b: np.ndarray
    radius: float


@dataclass(frozen=True)
class Inertial:
    """Mass properties in the link frame (solid cylinder of the segment; a documented approximation)."""

    link: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3 about the COM, link-frame axes


def _to_link(link: str, p_world: np.ndarray) -> np.ndarray:
    T = link_poses_at(np.zeros(N_JOINTS))[LINK_NAMES.index(link)]
    return T[:3, :3].T @ (np.asarray(p_world, dtype=float) - T[:3, 3])


def _dir_to_link(link: str, d_world: np.ndarray) -> np.ndarray:
    T = link_poses_at(np.zeros(N_JOINTS))[LINK_NAMES.index(link)]
    return T[:3, :3].T @ np.asarray(d_world, dtype=float)


def capsules() -> list[Capsule]:
    out = []
    for s in SEGMENTS:
        # Caps reach beyond the end points by the radius; inset them so neighbours overlap only slightly.
        inset = min(s.radius * 0.5, (s.z1 - s.z0) / 2)
        a = _to_link(s.link, [0.0, s.y, s.z0 + inset])
        b = _to_link(s.link, [0.0, s.y, s.z1 - inset])
        out.append(Capsule(s.link, a, b, s.radius))
    return out


def inertials() -> list[Inertial]:
    out = []
    for s in SEGMENTS:
        length = s.z1 - s.z0
        com = _to_link(s.link, [0.0, s.y, 0.5 * (s.z0 + s.z1)])
        ixx = s.mass * (3 * s.radius**2 + length**2) / 12.0
        izz = s.mass * s.radius**2 / 2.0
        axis = _dir_to_link(s.link, [0.0, 0.0, 1.0])
        inertia = ixx * np.eye(3) + (izz - ixx) * np.outer(axis, axis)
        out.append(Inertial(s.link, s.mass, com, inertia))
    return out


def segment_of(link: str) -> Segment:
    return next(s for s in SEGMENTS if s.link == link)
