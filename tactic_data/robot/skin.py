"""The 22-pad tactile skin: four mounts, each pad's pose and outward normal in its link frame.

The index of a pad in :data:`TAXELS` is its column in ``observation.tactile`` everywhere (driver,
simulator, dataset, controller). Pads are FlexiForce A502 squares (50.8 mm) lying tangent to the link
shell; their frame has z along the outward normal and x along the link axis.

Mounts (seed G-A): two wrist mounts of 5 pads around the spherical wrists, 6 on the forearm and 6 on
the upper arm (two rows of three facing the arm's front, +x at q = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tactic_data.robot import gen3

PAD_SIZE = 0.0508  # m, side of the square sensing area
PAD_THICKNESS = 0.004  # m, pad plus foam standing off the shell


@dataclass(frozen=True)
class Mount:
    """A ring of pads on one link: heights at q = 0 and azimuths around the link axis."""

    name: str
    link: str
    heights: tuple[float, ...]  # m, base frame at q = 0
    azimuths_deg: tuple[float, ...]  # around the axis; 0 deg = +x at q = 0


@dataclass(frozen=True)
class Taxel:
    """One pad. ``position``/``normal``/``rotation`` are in the frame of ``link``."""

    index: int
    name: str
    mount: str
    link: str
    position: np.ndarray = field(repr=False)  # (3,) pad centre
    normal: np.ndarray = field(repr=False)  # (3,) outward unit normal
    rotation: np.ndarray = field(repr=False)  # (3, 3) pad frame; column 2 is the normal
    size: float = PAD_SIZE

    @property
    def frame(self) -> str:
        """Name of the pad's fixed frame in the generated URDF/MJCF."""
        return f"taxel_{self.index:02d}"


_z = gen3._Z  # segment boundary heights at q = 0
MOUNTS: tuple[Mount, ...] = (
    Mount("wrist_1", "spherical_wrist_1_link", (0.5 * (_z[5] + _z[6]),), (0.0, 72.0, 144.0, 216.0, 288.0)),
    Mount("wrist_2", "spherical_wrist_2_link", (0.5 * (_z[6] + _z[7]),), (0.0, 72.0, 144.0, 216.0, 288.0)),
    Mount("forearm", "forearm_link", (_z[4] + 0.060, _z[4] + 0.140), (-60.0, 0.0, 60.0)),
    Mount("upper_arm", "half_arm_2_link", (_z[3] + 0.060, _z[3] + 0.140), (-60.0, 0.0, 60.0)),
)


def _build_taxels() -> tuple[Taxel, ...]:
    taxels: list[Taxel] = []
    for mount in MOUNTS:
        seg = gen3.segment_of(mount.link)
        ring = seg.radius + PAD_THICKNESS
        for h_i, height in enumerate(mount.heights):
            for az in mount.azimuths_deg:
                phi = math.radians(az)
                radial = np.array([math.cos(phi), math.sin(phi), 0.0])
                centre = np.array([0.0, seg.y, height]) + ring * radial
                x_axis = np.array([0.0, 0.0, 1.0])
                y_axis = np.cross(radial, x_axis)
                r_world = np.column_stack([x_axis, y_axis, radial])
                pos = gen3._to_link(mount.link, centre)
                rot = np.column_stack([gen3._dir_to_link(mount.link, r_world[:, c]) for c in range(3)])
                idx = len(taxels)
                name = f"{mount.name}_{h_i}_{int(az) % 360:03d}"
                taxels.append(Taxel(idx, name, mount.name, mount.link, pos, rot[:, 2].copy(), rot))
    for t in taxels:
        t.position.setflags(write=False)
        t.normal.setflags(write=False)
        t.rotation.setflags(write=False)
    return tuple(taxels)


#: The 22 pads in ``observation.tactile`` order.
TAXELS: tuple[Taxel, ...] = _build_taxels()
N_TAXELS = len(TAXELS)
TAXEL_NAMES: tuple[str, ...] = tuple(t.name for t in TAXELS)
assert N_TAXELS == 22, N_TAXELS
