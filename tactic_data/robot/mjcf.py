"""Write the Gen3 + skin MJCF from :mod:`tactic_data.robot.gen3` and :mod:`tactic_data.robot.skin`.

Same source of truth as the URDF (:mod:`tactic_data.robot.urdf`): link frames from the DH table, the same
capsules, inertias and limits. What MuJoCo adds on top:

* each pad is a thin box geom (50.8 x 50.8 x 4 mm) in its own welded child body ``taxel_XX`` whose frame
  is the taxel frame (z = outward normal, origin on the sensing surface), covered by a site of the same
  footprint and a ``touch`` sensor named ``taxel_XX``. MuJoCo's touch sensor sums the normal forces of
  the contacts of the site's body inside the site volume, so a pad reads only its own normal load (in N)
  and contact on the bare capsule between pads reads on no pad, as on the real skin;
* a joint-space impedance controller made of MuJoCo actuators, run inside ``mj_step`` at the physics
  rate: per joint an ``intvelocity`` actuator (its activation integrates the commanded joint velocity
  into the reference position q_ref, clamped to the soft position range; force kp (q_ref - q)) and a
  ``velocity`` actuator (force kd (dq_cmd - dq)). Gravity is compensated through ``gravcomp`` on every
  link routed to the actuators (``actuatorgravcomp``), and the sum of PD and gravity torques on a joint
  is clipped to the Gen3's effort limit (``actuatorfrcrange``). Gains here are defaults; the simulator
  overwrites them from its config.

Actuator ``i`` (0..6) is joint_{i+1}'s position servo, actuator ``7 + i`` its velocity servo.
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

import numpy as np
from scipy.spatial.transform import Rotation

from tactic_data.robot import gen3
from tactic_data.robot.skin import PAD_SIZE, PAD_THICKNESS, TAXELS

#: Default impedance gains (N·m/rad, N·m·s/rad); the simulator's config overrides them.
DEFAULT_KP = (400.0, 400.0, 400.0, 400.0, 150.0, 150.0, 100.0)
DEFAULT_KD = (40.0, 40.0, 40.0, 30.0, 8.0, 8.0, 5.0)
#: Reflected rotor inertia (kg·m²) of the Gen3's large and small actuators (harmonic drives, ratio ~100).
ARMATURE = (0.3, 0.3, 0.3, 0.3, 0.1, 0.1, 0.1)
JOINT_DAMPING = 0.1  # N·m·s/rad viscous friction in each joint
#: Soft position range kept by the reference: hard limits less this margin (rad).
LIMIT_MARGIN = 0.02

#: Sliding friction of the arm's shell and of the pads (foam-backed FSRs); ``priority`` makes these win
#: over the other geom's friction in every robot contact.
SHELL_FRICTION = 0.4
PAD_FRICTION = 0.5
ROBOT_CONTYPE = 1  # robot geoms collide with the environment, never with each other
ROBOT_CONAFFINITY = 2
ENV_CONTYPE = 3  # environment geoms collide with the robot and with each other
ENV_CONAFFINITY = 3


def _fmt(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in np.ravel(v))


def _quat(R: np.ndarray) -> str:
    return _fmt(Rotation.from_matrix(R).as_quat(scalar_first=True))


def _pose(el: ET.Element, T: np.ndarray) -> None:
    el.set("pos", _fmt(T[:3, 3]))
    el.set("quat", _quat(T[:3, :3]))


def reference_range() -> tuple[np.ndarray, np.ndarray]:
    """Range the impedance reference q_ref is clamped to (soft ±2π on continuous joints)."""
    lower, upper = gen3.position_limits(soft_continuous=True)
    hard = ~np.asarray(gen3.CONTINUOUS)
    return lower + LIMIT_MARGIN * hard, upper - LIMIT_MARGIN * hard


def _add_pad(parent: ET.Element, taxel) -> None:
    body = ET.SubElement(parent, "body", name=taxel.frame)
    _pose(body, gen3.homogeneous(taxel.rotation, taxel.position))
    half = PAD_SIZE / 2
    ET.SubElement(
        body, "geom", name=f"{taxel.frame}_pad", type="box", size=_fmt([half, half, PAD_THICKNESS / 2]),
        pos=_fmt([0, 0, -PAD_THICKNESS / 2]), mass="0.002", material="pad",
        contype=str(ROBOT_CONTYPE), conaffinity=str(ROBOT_CONAFFINITY), condim="3",
        friction=_fmt([PAD_FRICTION, 0.005, 0.0001]), priority="1",
    )
    # The site covers the whole pad body (slightly larger, so contacts at the rim count too).
    ET.SubElement(
        body, "site", name=taxel.frame, type="box", size=_fmt([half + 0.002, half + 0.002, PAD_THICKNESS]),
        pos=_fmt([0, 0, -PAD_THICKNESS / 2]), group="5", rgba="0 0 0 0",
    )


def arm_element() -> tuple[ET.Element, ET.Element, ET.Element]:
    """The arm as MJCF elements (base body, actuator block, sensor block) for a scene builder to insert.

    Names are the URDF's (``joint_1``, ``forearm_link``, ``tool_frame`` site, ``taxel_00`` body/site/sensor).
    """
    caps = {c.link: c for c in gen3.capsules()}
    inert = {i.link: i for i in gen3.inertials()}
    origins = [np.eye(4)] + list(gen3.joint_origins())
    lower, upper = gen3.position_limits(soft_continuous=True)
    taxels_by_link: dict[str, list] = {}
    for t in TAXELS:
        taxels_by_link.setdefault(t.link, []).append(t)

    root = parent = None
    for i, link in enumerate(gen3.LINK_NAMES):
        body = ET.Element("body", name=link, gravcomp="1")
        _pose(body, origins[i])
        if i > 0:
            j = i - 1
            attrs = dict(
                name=gen3.JOINT_NAMES[j], type="hinge", axis="0 0 1", armature=f"{ARMATURE[j]:g}",
                damping=f"{JOINT_DAMPING:g}", actuatorgravcomp="true",
                actuatorfrcrange=_fmt([-gen3.EFFORT_LIMIT[j], gen3.EFFORT_LIMIT[j]]),
            )
            if not gen3.CONTINUOUS[j]:
                attrs.update(limited="true", range=_fmt([lower[j], upper[j]]))
            ET.SubElement(body, "joint", **attrs)
        inertial = inert[link]
        evals, evecs = np.linalg.eigh(inertial.inertia)
        if np.linalg.det(evecs) < 0:
            evecs[:, 0] *= -1
        ET.SubElement(body, "inertial", pos=_fmt(inertial.com), mass=f"{inertial.mass:.6g}",
                      diaginertia=_fmt(evals), quat=_quat(evecs))
        c = caps[link]
        ET.SubElement(
            body, "geom", name=f"{link}_collision", type="capsule", fromto=_fmt(np.concatenate([c.a, c.b])),
            size=f"{c.radius:.6g}", material="arm", contype=str(ROBOT_CONTYPE),
            conaffinity=str(ROBOT_CONAFFINITY), mass="0", friction=_fmt([SHELL_FRICTION, 0.005, 0.0001]),
            priority="1",
        )
        for t in taxels_by_link.get(link, []):
            _add_pad(body, t)
        if link == gen3.LINK_NAMES[-1]:
            site = ET.SubElement(body, "site", name=gen3.TOOL_FRAME, size="0.01", group="5", rgba="0 0 0 0")
            _pose(site, gen3.tool_origin())
        if parent is None:
            root = body
        else:
            parent.append(body)
        parent = body

    act_lo, act_hi = reference_range()
    actuators = ET.Element("actuator")
    for j, joint in enumerate(gen3.JOINT_NAMES):
        ET.SubElement(actuators, "intvelocity", name=f"{joint}_position", joint=joint, kp=f"{DEFAULT_KP[j]:g}",
                      actrange=_fmt([act_lo[j], act_hi[j]]),
                      ctrlrange=_fmt([-gen3.VELOCITY_LIMIT[j], gen3.VELOCITY_LIMIT[j]]))
    for j, joint in enumerate(gen3.JOINT_NAMES):
        ET.SubElement(actuators, "velocity", name=f"{joint}_velocity", joint=joint, kv=f"{DEFAULT_KD[j]:g}",
                      ctrlrange=_fmt([-gen3.VELOCITY_LIMIT[j], gen3.VELOCITY_LIMIT[j]]))
    sensors = ET.Element("sensor")
    for t in TAXELS:
        ET.SubElement(sensors, "touch", name=t.frame, site=t.frame)
    return root, actuators, sensors


def mjcf_string(timestep: float = 0.001) -> str:
    """A standalone MJCF of the arm on a fixed base (physics at ``timestep``, implicit-fast integrator)."""
    model = ET.Element("mujoco", model="kinova_gen3_tactic")
    ET.SubElement(model, "compiler", angle="radian", autolimits="true")
    ET.SubElement(model, "option", timestep=f"{timestep:g}", integrator="implicitfast")
    asset = ET.SubElement(model, "asset")
    ET.SubElement(asset, "material", name="arm", rgba="0.35 0.38 0.42 1")
    ET.SubElement(asset, "material", name="pad", rgba="0.85 0.75 0.2 1")
    world = ET.SubElement(model, "worldbody")
    base, actuators, sensors = arm_element()
    world.append(base)
    model.append(actuators)
    model.append(sensors)
    ET.indent(model)
    return ET.tostring(model, encoding="unicode") + "\n"
