"""The Gen3 + skin model: the URDF Pinocchio loads, the DH flange position, the 22 pads."""

import math
from collections import Counter

import numpy as np
import pinocchio as pin
import pytest

from tactic_data.robot import TAXELS, Kinematics, gen3, gen3_urdf_path


def dh_flange_pose(q):
    """Kinova's classical DH table (Gen3 user guide), multiplied out independently of the model code."""
    alpha = [math.pi] + [math.pi / 2] * 6 + [math.pi]
    d = [0, -(0.1564 + 0.1284), -(0.0054 + 0.0064), -(0.2104 + 0.2104), -(0.0064 + 0.0064),
         -(0.2084 + 0.1059), 0, -(0.1059 + 0.0615)]
    theta = [0, q[0]] + [math.pi + qi for qi in q[1:]] + [math.pi]
    T = np.eye(4)
    for a, di, th in zip(alpha, d, theta):
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(a), math.sin(a)
        T = T @ np.array([[ct, -st * ca, st * sa, 0], [st, ct * ca, -ct * sa, 0], [0, sa, ca, di], [0, 0, 0, 1]])
    return T


def test_urdf_loads_in_pinocchio_with_named_joints_and_tool_frame():
    model = pin.buildModelFromUrdf(str(gen3_urdf_path()))
    assert model.nq == 7 and model.nv == 7
    assert [model.names[i] for i in range(1, model.njoints)] == [f"joint_{i}" for i in range(1, 8)]
    assert model.existFrame("tool_frame")
    for t in TAXELS:
        assert model.existFrame(t.link) and model.existFrame(t.frame)
    np.testing.assert_allclose(model.velocityLimit, gen3.VELOCITY_LIMIT)
    np.testing.assert_allclose(model.effortLimit, gen3.EFFORT_LIMIT)
    assert model.upperPositionLimit[1] == pytest.approx(2.41)
    assert model.upperPositionLimit[3] == pytest.approx(2.66)
    assert model.upperPositionLimit[5] == pytest.approx(2.23)
    assert model.upperPositionLimit[0] == pytest.approx(2 * math.pi)


def test_tool_frame_at_zero_is_where_the_dh_table_puts_the_flange():
    tool = Kinematics().tool_pose(np.zeros(7))
    np.testing.assert_allclose(tool[:3, 3], [0.0, -0.0246, 1.1873], atol=1e-12)
    np.testing.assert_allclose(tool, dh_flange_pose(np.zeros(7)), atol=1e-12)


def test_tool_pose_matches_the_dh_table_at_random_configurations():
    kin = Kinematics()
    lo, hi = gen3.position_limits()
    for q in np.random.default_rng(1).uniform(lo, hi, size=(50, 7)):
        np.testing.assert_allclose(kin.tool_pose(q), dh_flange_pose(q), atol=1e-12)


def test_skin_has_22_pads_in_four_mounts_of_5_5_6_6():
    assert len(TAXELS) == 22
    assert [t.index for t in TAXELS] == list(range(22))
    assert Counter(t.mount for t in TAXELS) == {"wrist_1": 5, "wrist_2": 5, "forearm": 6, "upper_arm": 6}
    assert len({t.name for t in TAXELS}) == 22
    for t in TAXELS:
        assert t.size == pytest.approx(0.0508)
        assert np.linalg.norm(t.normal) == pytest.approx(1.0)
        np.testing.assert_allclose(t.rotation @ t.rotation.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(t.rotation[:, 2], t.normal)


def test_pads_sit_on_their_link_shell_and_face_outward():
    kin = Kinematics().compute(np.zeros(7), jacobians=False)
    for t, pos, nrm in zip(TAXELS, kin.taxel_positions, kin.taxel_normals):
        seg = gen3.segment_of(t.link)
        axis_point = np.array([0.0, seg.y, pos[2]])  # at q = 0 every link axis is vertical
        radial = pos - axis_point
        assert seg.z0 < pos[2] < seg.z1, t.name
        assert np.linalg.norm(radial) == pytest.approx(seg.radius + 0.004, abs=1e-9), t.name
        np.testing.assert_allclose(nrm, radial / np.linalg.norm(radial), atol=1e-9)


def test_capsules_and_inertias_are_physical():
    caps = gen3.capsules()
    assert [c.link for c in caps] == list(gen3.LINK_NAMES)
    for c in caps:
        assert 0.03 <= c.radius <= 0.06
    total = sum(i.mass for i in gen3.inertials())
    assert 7.0 < total < 9.0  # Kinova: ~8.2 kg for the 7-DoF arm
    for i in gen3.inertials():
        assert np.all(np.linalg.eigvalsh(i.inertia) > 0)
