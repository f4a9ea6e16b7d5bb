"""A jointed caregiving manikin lying supine on a bed, with ArUco markers on its head and limb segments.

Manikin frame (the torso body): y along the body towards the head, z out of the chest (up when supine),
x to the manikin's left, which faces away from the robot at yaw 0. Segments are capsules (a sphere for
the head) with light but human-proportioned masses (8.3 kg at ``mass_scale`` 1, 3.3 kg at the default
0.4); every joint is a hinge with passive stiffness and damping. The torso's centre of mass sits 3 cm
below its axis, so the body rests supine and rolls back when released. The trunk grips the mattress
(``friction``), the limbs slide on the sheet (``limb_friction``). The manikin does not collide with itself (its segments
overlap at the joints), only with the bed and the robot.

Joints: ``neck`` (head roll about the body axis), ``lumbar`` (pelvis roll), ``{near,far}_shoulder``
(abduction in the bed plane), ``{near,far}_elbow`` (flexion in the bed plane), ``{near,far}_hip``
(abduction), ``{near,far}_knee`` (flexion). "near" is the side facing the robot (-x at yaw 0).
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

import cv2
import numpy as np

from tactic_data.sim.config import ManikinConfig
from tactic_data.sim.world import SceneParts, env_geom

BED_TOP = 0.10  # m, height of the mattress surface
BED_X = (0.15, 1.30)  # m, extent of the bed towards the robot / away from it
BED_Y = (-1.0, 1.0)
TORSO_RADIUS = 0.11  # m, the chest is a capsule lying along the body
PELVIS_RADIUS = 0.10
#: Shoulder pivot (lateral, up) from the chest axis, m. Low and near the middle: the arm hangs outwards
#: and down from it at a shallow angle, so when the trunk turns onto that side the pivot pushes the arm
#: out along the sheet instead of wedging it against the mattress (a steep lever inside the friction
#: cone locks the roll).
SHOULDER_PIVOT = (0.03, -0.04)
ARM_LATERAL = 0.165  # m, the upper arm's axis beside the body axis
MANIKIN_CONTYPE, MANIKIN_CONAFFINITY = 2, 1  # collides with robot (conaffinity 2) and bed (3), not itself

#: marker id per segment (cv2.aruco DICT_4X4_50)
MARKERS = {"head": 0, "torso": 1, "near_upper_arm": 2, "near_forearm": 3, "far_upper_arm": 4,
           "far_forearm": 5, "near_thigh": 6, "far_thigh": 7, "near_shin": 8, "far_shin": 9}
ARUCO_DICT = cv2.aruco.DICT_4X4_50


def marker_png(marker_id: int, pixels: int = 120) -> bytes:
    """A marker image with a white quiet zone, PNG-encoded (generated with cv2.aruco)."""
    dictionary = cv2.aruco.getPredefinedDictionary(ARUCO_DICT)
    inner = cv2.aruco.generateImageMarker(dictionary, marker_id, pixels)
    pad = pixels // 6
    img = cv2.copyMakeBorder(inner, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    img = cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise RuntimeError("could not encode an ArUco marker image")
    return buf.tobytes()


def _f(*v) -> str:
    return " ".join(f"{float(x):.6g}" for x in v)


class ManikinBuilder:
    def __init__(self, cfg: ManikinConfig):
        self.cfg = cfg
        self.s = cfg.scale
        self.m = cfg.mass_scale

    def _geom(self, body: ET.Element, name: str, limb: bool = False, **attrs) -> ET.Element:
        attrs.setdefault("rgba", "0.93 0.78 0.66 1")
        if limb:  # limbs slide on the sheet (their friction wins over the bed's)
            attrs.setdefault("friction", f"{self.cfg.limb_friction} 0.005 0.0001")
            attrs.setdefault("priority", "1")
        attrs.setdefault("friction", f"{self.cfg.friction} 0.005 0.0001")
        return ET.SubElement(body, "geom", name=f"manikin_{name}", contype=str(MANIKIN_CONTYPE),
                             conaffinity=str(MANIKIN_CONAFFINITY), condim="3",
                             **{k: str(v) for k, v in attrs.items()})

    def _joint(self, body: ET.Element, name: str, axis, lo_deg: float, hi_deg: float,
               stiffness: float | None = None) -> None:
        ET.SubElement(body, "joint", name=f"manikin_{name}", type="hinge", axis=_f(*axis),
                      range=_f(np.radians(lo_deg), np.radians(hi_deg)), limited="true",
                      stiffness=f"{self.cfg.joint_stiffness if stiffness is None else stiffness:g}",
                      damping=f"{self.cfg.joint_damping:g}", armature="0.002")

    def _marker(self, body: ET.Element, part: str, pos, quat="1 0 0 0") -> None:
        half = self.cfg.marker_size / 2
        ET.SubElement(body, "geom", name=f"manikin_marker_{part}", type="box", size=_f(half, half, 0.001),
                      pos=_f(*pos), quat=quat, material=f"aruco_{MARKERS[part]}", contype="0",
                      conaffinity="0", mass="0")

    def assets(self) -> tuple[list[ET.Element], dict[str, bytes]]:
        els, files = [], {}
        for part, mid in MARKERS.items():
            fname = f"aruco_{mid}.png"
            files[fname] = marker_png(mid)
            els.append(ET.Element("texture", name=f"aruco_{mid}", type="2d", file=fname))
            els.append(ET.Element("material", name=f"aruco_{mid}", texture=f"aruco_{mid}", specular="0",
                                  shininess="0"))
        return els, files

    def _arm(self, torso: ET.Element, side: str, sign: float) -> None:
        s, m = self.s, self.m
        r = 0.04 * s
        # The shoulder sits inside the chest's outline (SHOULDER_PIVOT) so the lower arm does not prop the
        # body when it turns onto that side; the arm itself lies beside the chest on the mattress.
        px, pz = SHOULDER_PIVOT
        upper = ET.SubElement(torso, "body", name=f"manikin_{side}_upper_arm", pos=_f(sign * px * s, 0.17 * s, pz * s))
        # Abduction swings the arm outwards (towards -x for the near arm, +x for the far one); the roll
        # hinge (about the body axis) lets the arm stay on the mattress while the trunk turns.
        self._joint(upper, f"{side}_shoulder_roll", (0, 1, 0), -150, 150)
        self._joint(upper, f"{side}_shoulder", (0, 0, sign), -10, 100)
        drop = TORSO_RADIUS * s - r + pz * s
        lat = sign * (ARM_LATERAL - px) * s  # the arm's axis lies 0.165 m beside the body axis
        self._geom(upper, f"{side}_upper_arm", limb=True, type="capsule",
                   fromto=_f(lat, 0, -drop, lat, -0.27 * s, -drop), size=f"{r:g}", mass=f"{0.3 * m:g}")
        self._marker(upper, f"{side}_upper_arm", (lat, -0.14 * s, r + 0.002 - drop))
        fore = ET.SubElement(upper, "body", name=f"manikin_{side}_forearm", pos=_f(lat, -0.29 * s, -drop))
        self._joint(fore, f"{side}_elbow", (0, 0, -sign), -5, 120, stiffness=max(self.cfg.joint_stiffness, 2.0))
        self._geom(fore, f"{side}_forearm", limb=True, type="capsule", fromto=_f(0, 0, 0, 0, -0.25 * s, 0),
                   size=f"{0.035 * s:g}", mass=f"{0.25 * m:g}")
        self._marker(fore, f"{side}_forearm", (0, -0.12 * s, 0.035 * s + 0.002))

    def _leg(self, pelvis: ET.Element, side: str, sign: float) -> None:
        s, m = self.s, self.m
        # The hip pivot sits near the pelvis axis (like the shoulder) and the thigh lies beside it.
        thigh = ET.SubElement(pelvis, "body", name=f"manikin_{side}_thigh", pos=_f(sign * 0.035 * s, -0.12 * s, 0))
        self._joint(thigh, f"{side}_hip_roll", (0, 1, 0), -100, 100)
        self._joint(thigh, f"{side}_hip", (0, 0, sign), -15, 45)
        lat, drop = sign * 0.055 * s, -(PELVIS_RADIUS - 0.065) * s
        self._geom(thigh, f"{side}_thigh", limb=True, type="capsule", fromto=_f(lat, 0, drop, lat, -0.40 * s, drop),
                   size=f"{0.065 * s:g}", mass=f"{0.7 * m:g}")
        self._marker(thigh, f"{side}_thigh", (lat, -0.2 * s, drop + 0.065 * s + 0.002))
        shin = ET.SubElement(thigh, "body", name=f"manikin_{side}_shin", pos=_f(lat, -0.42 * s, drop - 0.015 * s))
        self._joint(shin, f"{side}_knee", (1, 0, 0), -5, 90)
        self._geom(shin, f"{side}_shin", limb=True, type="capsule", fromto=_f(0, 0, 0, 0, -0.40 * s, 0),
                   size=f"{0.05 * s:g}", mass=f"{0.45 * m:g}")
        self._marker(shin, f"{side}_shin", (0, -0.2 * s, 0.05 * s + 0.002))

    def manikin(self) -> ET.Element:
        s, m = self.s, self.m
        r = TORSO_RADIUS * s
        torso = ET.Element("body", name="manikin_torso", pos=_f(0.6, 0, BED_TOP + r))
        ET.SubElement(torso, "freejoint", name="manikin_root")
        mass = 3.0 * m
        length = 0.36 * s
        i_axis = mass * r * r / 2
        i_side = mass * (3 * r * r + length * length) / 12
        ET.SubElement(torso, "inertial", pos=_f(0, 0, -0.02 * s), mass=f"{mass:g}",
                      diaginertia=_f(i_side, i_axis, i_side))
        self._geom(torso, "torso", type="capsule", fromto=_f(0, -0.18 * s, 0, 0, 0.18 * s, 0), size=f"{r:g}",
                   mass="0")
        self._marker(torso, "torso", (0, 0.05 * s, r + 0.002))
        head = ET.SubElement(torso, "body", name="manikin_head", pos=_f(0, 0.40 * s, -(r - 0.09 * s)))
        self._joint(head, "neck", (0, 1, 0), -80, 80, stiffness=max(self.cfg.joint_stiffness, 0.5))
        self._geom(head, "head", type="sphere", size=f"{0.09 * s:g}", mass=f"{0.7 * m:g}")
        self._marker(head, "head", (0, 0, 0.09 * s + 0.002))
        pelvis = ET.SubElement(torso, "body", name="manikin_pelvis", pos=_f(0, -0.36 * s, -(r - PELVIS_RADIUS * s)))
        self._joint(pelvis, "lumbar", (0, 1, 0), -45, 45, stiffness=max(self.cfg.joint_stiffness, 5.0))
        self._geom(pelvis, "pelvis", type="capsule", fromto=_f(0, -0.06 * s, 0, 0, 0.06 * s, 0),
                   size=f"{PELVIS_RADIUS * s:g}", mass=f"{1.2 * m:g}")
        for side, sign in (("near", -1.0), ("far", 1.0)):
            self._arm(torso, side, sign)
            self._leg(pelvis, side, sign)
        return torso


def bed_body() -> ET.Element:
    bed = ET.Element("body", name="obstacle_bed")
    hx, hy = (BED_X[1] - BED_X[0]) / 2, (BED_Y[1] - BED_Y[0]) / 2
    env_geom(bed, "obstacle_bed", type="box", size=_f(hx, hy, BED_TOP / 2),
             pos=_f((BED_X[0] + BED_X[1]) / 2, (BED_Y[0] + BED_Y[1]) / 2, BED_TOP / 2), rgba="0.85 0.88 0.92 1",
             friction="0.6 0.005 0.0001")
    return bed


def manikin_scene(cfg: ManikinConfig) -> SceneParts:
    builder = ManikinBuilder(cfg)
    assets, files = builder.assets()
    return SceneParts(bodies=[bed_body(), builder.manikin()], assets=assets, files=files)


def roll_angle(R_body: np.ndarray, body_axis: np.ndarray) -> float:
    """Signed turn of a body's z axis (chest / face) about the horizontal body axis, from world up.

    Positive = rolled towards +x (away from the robot)."""
    axis = np.asarray(body_axis, float)
    axis = axis - axis[2] * np.array([0, 0, 1.0])
    axis /= max(np.linalg.norm(axis), 1e-9)
    lateral = np.cross(axis, [0.0, 0.0, 1.0])  # horizontal, perpendicular to the body (+x at yaw 0)
    z = R_body[:, 2]
    return float(np.arctan2(z @ lateral, z[2]))
