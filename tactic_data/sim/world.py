"""The simulated world: the Gen3 MJCF + a task's scene + the fixed camera, compiled once per environment.

:class:`World` owns the MuJoCo model/data and the low-level controller. Time is counted in integer
physics steps, so :attr:`World.time_ns` is exact (every sample in the product is stamped with it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.etree import ElementTree as ET

import mujoco
import numpy as np

from tactic_data.robot import TAXELS, gen3
from tactic_data.robot.mjcf import ENV_CONAFFINITY, ENV_CONTYPE, arm_element, reference_range
from tactic_data.sim.config import CameraConfig, ControllerConfig

N = gen3.N_JOINTS
CAMERA_NAME = "scene_camera"

#: Segmentation classes (values of the segmentation image). Geoms are classed by name prefix.
BACKGROUND, ROBOT, OBSTACLE, MANIKIN = 0, 1, 2, 3
SEGMENTATION_CLASSES = {"background": BACKGROUND, "robot": ROBOT, "obstacle": OBSTACLE, "manikin": MANIKIN}


@dataclass
class SceneParts:
    """What a task adds to the world: bodies under <worldbody>, assets, and in-memory asset files."""

    bodies: list[ET.Element] = field(default_factory=list)
    assets: list[ET.Element] = field(default_factory=list)
    files: dict[str, bytes] = field(default_factory=dict)
    contacts: list[ET.Element] = field(default_factory=list)


def env_geom(parent: ET.Element, name: str, **attrs) -> ET.Element:
    """A geom of the environment (collides with the robot and with other environment geoms)."""
    attrs.setdefault("contype", str(ENV_CONTYPE))
    attrs.setdefault("conaffinity", str(ENV_CONAFFINITY))
    return ET.SubElement(parent, "geom", name=name, **{k: str(v) for k, v in attrs.items()})


def look_at(pos, lookat, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera rotation (columns: right, down, forward = OpenCV optical frame) looking from pos to lookat."""
    pos, lookat, up = (np.asarray(v, dtype=float) for v in (pos, lookat, up))
    forward = lookat - pos
    if np.linalg.norm(forward) < 1e-9:
        raise ValueError(f"camera_pos {pos.tolist()} and camera_lookat {lookat.tolist()} coincide")
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-6:
        raise ValueError("camera looks straight along the up axis; move camera_pos or camera_lookat")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.column_stack([right, down, forward])


def scene_xml(parts: SceneParts, camera: CameraConfig, camera_pos, camera_lookat, timestep: float) -> str:
    root = ET.Element("mujoco", model="tactic_sim")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep=f"{timestep:g}", integrator="implicitfast", cone="pyramidal")
    ET.SubElement(root, "statistic", extent="2", center="0.5 0 0.3")  # fixes znear/zfar in metres below
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth=str(max(camera.width, 640)), offheight=str(max(camera.height, 480)))
    # No shadows and no multisampling: they dominate software-EGL render time. Curved geoms with 16
    # slices x 8 stacks (MuJoCo's default 28 x 16 costs ~35 % more; the depth of a 0.11 m chord is off <= 2 mm).
    ET.SubElement(visual, "quality", shadowsize="0", offsamples="0", numslices="16", numstacks="8")
    ET.SubElement(visual, "map", znear="0.02", zfar="5")  # x extent 2: 0.04 m .. 10 m
    ET.SubElement(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5", specular="0 0 0")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "material", name="arm", rgba="0.35 0.38 0.42 1")
    ET.SubElement(asset, "material", name="pad", rgba="0.85 0.75 0.2 1")
    ET.SubElement(asset, "texture", name="floor_tex", type="2d", builtin="checker", rgb1="0.55 0.55 0.52",
                  rgb2="0.45 0.45 0.43", width="64", height="64")
    ET.SubElement(asset, "material", name="floor", texture="floor_tex", texrepeat="8 8")
    for el in parts.assets:
        asset.append(el)
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", name="sun", directional="true", pos="0 0 3", dir="0.2 0.3 -1",
                  castshadow="false", diffuse="0.6 0.6 0.6")
    # Coarse render grid (1 m): fine tessellation of the floor costs render time on software GL.
    env_geom(world, "background_floor", type="plane", size="3 3 1", pos="0 0 -0.001", material="floor")
    R = look_at(camera_pos, camera_lookat)
    # MuJoCo cameras look along -z with +y up: xyaxes = (right, up).
    fovy = np.degrees(2 * np.arctan(camera.height / 2 / focal_px(camera)))
    ET.SubElement(world, "camera", name=CAMERA_NAME, pos=" ".join(f"{v:.6g}" for v in camera_pos),
                  xyaxes=" ".join(f"{v:.9g}" for v in np.concatenate([R[:, 0], -R[:, 1]])), fovy=f"{fovy:.9g}")
    base, actuators, sensors = arm_element()
    world.append(base)
    for el in parts.bodies:
        world.append(el)
    if parts.contacts:
        contact = ET.SubElement(root, "contact")
        for el in parts.contacts:
            contact.append(el)
    root.append(actuators)
    root.append(sensors)
    return ET.tostring(root, encoding="unicode")


def focal_px(camera: CameraConfig) -> float:
    return camera.focal_px_at_640 * camera.width / 640.0


class World:
    """MuJoCo model + data of one scene, with the impedance controller and pad readout."""

    def __init__(self, parts: SceneParts, camera: CameraConfig, controller: ControllerConfig,
                 camera_pos, camera_lookat):
        if controller.physics_hz % controller.control_hz:
            raise ValueError(f"physics_hz ({controller.physics_hz}) must be a multiple of control_hz "
                             f"({controller.control_hz})")
        for key in ("kp", "kd"):
            if len(getattr(controller, key)) != N:
                raise ValueError(f"controller.{key} needs {N} values, got {len(getattr(controller, key))}")
        self.controller = controller
        self.camera_cfg = camera
        self.timestep_ns = 1_000_000_000 // controller.physics_hz
        self.substeps = controller.physics_hz // controller.control_hz
        xml = scene_xml(parts, camera, camera_pos, camera_lookat, 1.0 / controller.physics_hz)
        self.model = mujoco.MjModel.from_xml_string(xml, parts.files)
        self.data = mujoco.MjData(self.model)
        m = self.model
        kp, kd = np.asarray(controller.kp, float), np.asarray(controller.kd, float)
        m.actuator_gainprm[:N, 0] = kp
        m.actuator_biasprm[:N, 1] = -kp
        m.actuator_gainprm[N:, 0] = kd
        m.actuator_biasprm[N:, 2] = -kd
        self.qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in gen3.JOINT_NAMES])
        self.dofadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in gen3.JOINT_NAMES])
        self.touch_adr = np.array([m.sensor_adr[m.sensor(t.frame).id] for t in TAXELS])
        self.tool_site = m.site(gen3.TOOL_FRAME).id
        self.camera_id = m.camera(CAMERA_NAME).id
        self.pad_geoms = np.array([m.geom(f"{t.frame}_pad").id for t in TAXELS])
        self.ref_lo, self.ref_hi = reference_range()
        self.vel_limit = gen3.velocity_limits()
        self.geom_class = self._geom_classes()
        self.steps = 0  # physics steps since reset

    # ---- classes
    def _geom_classes(self) -> np.ndarray:
        m = self.model
        out = np.zeros(m.ngeom, dtype=np.uint8)
        arm_root = m.body(gen3.LINK_NAMES[0]).id
        for g in range(m.ngeom):
            name = m.geom(g).name
            if m.body_rootid[m.geom_bodyid[g]] == arm_root:
                out[g] = ROBOT
            elif name.startswith("obstacle"):
                out[g] = OBSTACLE
            elif name.startswith("manikin"):
                out[g] = MANIKIN
        return out

    # ---- state
    @property
    def time_ns(self) -> int:
        return self.steps * self.timestep_ns

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos[self.qadr].copy()

    @property
    def dq(self) -> np.ndarray:
        return self.data.qvel[self.dofadr].copy()

    @property
    def tau(self) -> np.ndarray:
        """Joint torques applied by the actuators (impedance + gravity compensation, after the effort clip)."""
        return self.data.qfrc_actuator[self.dofadr].copy()

    @property
    def pad_forces(self) -> np.ndarray:
        """The 22 pad normal forces in N, in TAXELS order."""
        return self.data.sensordata[self.touch_adr].copy()

    @property
    def reference(self) -> np.ndarray:
        """The controller's reference position q_ref (integrated command)."""
        return self.data.act[:N].copy()

    def tool_pose(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[self.tool_site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self.tool_site]
        return T

    def reset_arm(self, q: np.ndarray) -> None:
        """Place the arm at rest at ``q`` with the reference on it (call after mj_resetData)."""
        q = np.asarray(q, dtype=float)
        self.data.qpos[self.qadr] = q
        self.data.qvel[self.dofadr] = 0.0
        self.data.act[:N] = np.clip(q, self.ref_lo, self.ref_hi)
        self.data.ctrl[:] = 0.0

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.steps = 0

    # ---- control
    def set_command(self, dq_cmd) -> tuple[np.ndarray, np.ndarray]:
        """Hold ``dq_cmd`` (7 joint velocities, rad/s) until the next command.

        Returns (applied command, mask of clipped joints). A non-finite or mis-shaped command raises
        ValueError and the arm holds (the command is set to zero first).
        """
        cmd = np.asarray(dq_cmd, dtype=float)
        if cmd.shape != (N,):
            self.data.ctrl[:] = 0.0
            raise ValueError(f"action must be {N} joint velocities (rad/s), got shape {cmd.shape}; arm holds")
        if not np.all(np.isfinite(cmd)):
            self.data.ctrl[:] = 0.0
            bad = np.flatnonzero(~np.isfinite(cmd)).tolist()
            raise ValueError(f"action has non-finite values at joints {bad} ({cmd.tolist()}); command refused, "
                             "arm holds")
        applied = np.clip(cmd, -self.vel_limit, self.vel_limit)
        # Joints whose reference sits on its soft limit may not be driven further out.
        q_ref = self.data.act[:N]
        applied = np.where((q_ref >= self.ref_hi) & (applied > 0) | (q_ref <= self.ref_lo) & (applied < 0), 0.0,
                           applied)
        clipped = np.abs(applied - cmd) > 1e-12
        self.data.ctrl[:N] = applied
        self.data.ctrl[N:] = applied
        return applied, clipped

    def advance(self, n_steps: int) -> None:
        """Advance physics by ``n_steps`` steps (1 ms each by default) holding the current command."""
        if n_steps <= 0:
            return
        mujoco.mj_step(self.model, self.data, nstep=int(n_steps))
        self.steps += int(n_steps)
        # Anti-windup: a blocked arm must not integrate its reference without bound.
        q = self.data.qpos[self.qadr]
        e = self.controller.max_tracking_error
        self.data.act[:N] = np.clip(np.clip(self.data.act[:N], q - e, q + e), self.ref_lo, self.ref_hi)

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)
