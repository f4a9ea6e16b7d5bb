"""The simulated world: MJCF vs. the robot model, pad readings, camera depth / segmentation / intrinsics."""

from __future__ import annotations

from xml.etree import ElementTree as ET

import mujoco
import numpy as np
import pytest

import tactic_data.sim  # noqa: F401  (EGL before mujoco renders)
from scipy.spatial.transform import Rotation

from tactic_data.robot import TAXELS, Kinematics, gen3, mjcf_string
from tactic_data.sim.camera import SimCamera
from tactic_data.sim.config import CameraConfig, ControllerConfig
from tactic_data.sim.world import BACKGROUND, MANIKIN, OBSTACLE, ROBOT, SceneParts, World, env_geom

HOME = np.deg2rad([0.0, 15.0, 180.0, -130.0, 0.0, 55.0, 90.0])


def test_mjcf_frames_match_pinocchio_model():
    m = mujoco.MjModel.from_xml_string(mjcf_string())
    d = mujoco.MjData(m)
    kin = Kinematics(limits="ignore")
    rng = np.random.default_rng(0)
    assert m.nsensor == len(TAXELS) and m.nu == 14
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 7)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        ref = kin.compute(q)
        np.testing.assert_allclose(d.site("tool_frame").xpos, ref.tool_pose[:3, 3], atol=1e-9)
        pads = np.array([d.body(t.frame).xpos for t in TAXELS])
        np.testing.assert_allclose(pads, ref.taxel_positions, atol=1e-9)
        normals = np.array([d.body(t.frame).xmat.reshape(3, 3)[:, 2] for t in TAXELS])
        np.testing.assert_allclose(normals, ref.taxel_normals, atol=1e-9)


def _probe_world(pad: int, force: float) -> tuple[World, int]:
    """Arm at HOME and a free, gravity-compensated probe resting on pad ``pad``'s face."""
    kin = Kinematics(limits="ignore").compute(HOME)
    p, n = kin.taxel_positions[pad], kin.taxel_normals[pad]
    R = kin.link_poses[gen3.LINK_NAMES.index(TAXELS[pad].link)][:3, :3] @ TAXELS[pad].rotation
    quat = Rotation.from_matrix(R).as_quat(scalar_first=True)
    body = ET.Element("body", name="obstacle_probe", pos=" ".join(map(str, p + n * 0.0055)),
                      quat=" ".join(map(str, quat)), gravcomp="1")
    ET.SubElement(body, "freejoint", name="probe")
    env_geom(body, "obstacle_probe", type="box", size="0.012 0.012 0.005", mass="0.05")
    world = World(SceneParts(bodies=[body]), CameraConfig(), ControllerConfig(), [1.5, 0, 1], [0, 0, 0.5])
    world.reset()
    world.reset_arm(HOME)
    world.forward()
    probe = world.model.body("obstacle_probe").id
    world.data.xfrc_applied[probe, :3] = -force * n
    return world, probe


@pytest.mark.parametrize("pad", [0, 7, 12, 19])
def test_pressing_one_pad_reads_its_force_and_nothing_elsewhere(pad):
    world, probe = _probe_world(pad, force=10.0)
    readings = []
    for _ in range(60):
        world.advance(25)
        readings.append(world.pad_forces)
        # The probe's free drift is damped here so it settles (an external viscous damper).
        world.data.qvel[-6:] *= 0.5
    mean = np.mean(readings[-20:], axis=0)
    assert mean[pad] == pytest.approx(10.0, rel=0.10), mean
    others = np.delete(mean, pad)
    assert np.all(others < 0.5), others


def test_contact_on_bare_capsule_reads_on_no_pad():
    # A probe pressed on the bracelet (no pads) loads the arm but no taxel.
    kin = Kinematics(limits="ignore").compute(HOME)
    tool = kin.tool_pose
    p = tool[:3, 3] - tool[:3, 2] * 0.03 + tool[:3, 0] * 0.046
    body = ET.Element("body", name="obstacle_probe", pos=" ".join(map(str, p)), gravcomp="1")
    ET.SubElement(body, "freejoint", name="probe")
    env_geom(body, "obstacle_probe", type="sphere", size="0.005", mass="0.05")
    world = World(SceneParts(bodies=[body]), CameraConfig(), ControllerConfig(), [1.5, 0, 1], [0, 0, 0.5])
    world.reset()
    world.reset_arm(HOME)
    world.forward()
    world.data.xfrc_applied[world.model.body("obstacle_probe").id, :3] = -5.0 * tool[:3, 0]
    touched = False
    for _ in range(20):
        world.advance(25)
        world.data.qvel[-6:] *= 0.5
        touched |= any("bracelet" in world.model.geom(world.data.contact[i].geom1).name
                       or "bracelet" in world.model.geom(world.data.contact[i].geom2).name
                       for i in range(world.data.ncon))
        assert world.pad_forces.max() < 1e-9
    assert touched


@pytest.fixture(scope="module")
def camera_scene():
    """Camera at (0, -2, 0.5) looking along +y: an obstacle plate 1.5 m ahead (left half of the view), a
    manikin-named box in front of it (right), the arm far off to the side, the floor below."""
    plate = ET.Element("body", name="obstacle_plate")
    env_geom(plate, "obstacle_plate", type="box", size="0.6 0.005 0.4", pos="-0.3 -0.495 0.5")
    box = ET.Element("body", name="manikin_box")
    env_geom(box, "manikin_box", type="box", size="0.1 0.1 0.1", pos="0.25 -1.0 0.5")
    cam_pos, lookat = [0.0, -2.0, 0.5], [0.0, 0.0, 0.5]
    world = World(SceneParts(bodies=[plate, box]), CameraConfig(), ControllerConfig(), cam_pos, lookat)
    world.reset()
    world.reset_arm(np.zeros(7))
    world.forward()
    cam = SimCamera(world, cam_pos, lookat)
    frame = cam.render(segmentation=True)
    yield world, cam, frame
    cam.close()


def _project(cam: SimCamera, p_base) -> tuple[int, int, float]:
    T_cam_base = np.linalg.inv(cam.T_base_camera)
    pc = T_cam_base[:3, :3] @ np.asarray(p_base, float) + T_cam_base[:3, 3]
    uv = cam.K @ (pc / pc[2])
    return int(round(uv[0])), int(round(uv[1])), pc[2]


def test_depth_matches_a_plane_at_known_distance(camera_scene):
    world, cam, frame = camera_scene
    assert frame.depth.dtype == np.uint16 and frame.depth.shape == (240, 320)
    u, v, z = _project(cam, [-0.3, -0.5, 0.7])  # a point on the plate's face
    assert z == pytest.approx(1.5)
    patch = frame.depth[v - 3:v + 4, u - 3:u + 4].astype(float)
    assert np.all(np.abs(patch - 1500.0) <= 2.0), patch
    # Sky above everything is out of range: invalid (0).
    assert frame.depth[0, -1] == 0


def test_segmentation_classes_on_a_test_scene(camera_scene):
    world, cam, frame = camera_scene
    seg = frame.segmentation
    assert seg.dtype == np.uint8 and seg.shape == (240, 320)
    u, v, _ = _project(cam, [-0.3, -0.5, 0.7])
    assert seg[v, u] == OBSTACLE
    u, v, _ = _project(cam, [0.25, -1.1, 0.5])
    assert seg[v, u] == MANIKIN
    u, v, _ = _project(cam, [0.0, -0.0246, 1.16])  # the wrist of the arm (straight up), above the plate
    assert seg[v, u] == ROBOT
    assert seg[0, -1] == BACKGROUND
    u, v, _ = _project(cam, [0.8, 0.5, 0.0])  # the floor
    assert seg[v, u] == BACKGROUND
    assert frame.rgb.dtype == np.uint8 and frame.rgb.shape == (240, 320, 3)


def test_intrinsics_scale_with_resolution():
    world = World(SceneParts(), CameraConfig(width=640, height=480), ControllerConfig(), [1, 1, 1], [0, 0, 0])
    cam = SimCamera(world, [1, 1, 1], [0, 0, 0])
    assert cam.K[0, 0] == pytest.approx(385.0) and cam.K[0, 2] == pytest.approx(319.5)
    np.testing.assert_allclose(cam.T_base_camera[:3, 2], -np.ones(3) / np.sqrt(3))
    cam.close()
    small = CameraConfig()
    assert small.width == 320 and small.focal_px_at_640 * small.width / 640 == pytest.approx(192.5)
