"""BatchedKinematics (torch) against Kinematics (Pinocchio), finite differences and bad input."""

import numpy as np
import pytest
import torch

from tactic_data.robot import BatchedKinematics, Kinematics, gen3

FIELDS = ("link_poses", "tool_pose", "taxel_positions", "taxel_normals", "taxel_jacobians", "tool_jacobian")


def random_q(n, seed=0):
    lo, hi = gen3.position_limits()
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 7))


def test_batched_matches_pinocchio_to_1e9_on_10000_configurations():
    q = random_q(10_000)
    batched = BatchedKinematics(dtype=torch.float64)(torch.from_numpy(q))
    kin = Kinematics()
    worst = dict.fromkeys(FIELDS, 0.0)
    for i in range(len(q)):
        ref = kin.compute(q[i])
        for f in FIELDS:
            worst[f] = max(worst[f], float(np.abs(getattr(batched, f)[i].numpy() - getattr(ref, f)).max()))
    assert all(v <= 1e-9 for v in worst.values()), worst


def test_jacobians_match_finite_differences_of_the_forward_kinematics():
    bk = BatchedKinematics(dtype=torch.float64)
    q = torch.from_numpy(random_q(100, seed=3))
    res = bk(q)
    h = 1e-6
    for j in range(7):
        dq = torch.zeros(7, dtype=torch.float64)
        dq[j] = h
        plus, minus = bk(q + dq, jacobians=False, ), bk(q - dq, jacobians=False)
        d_taxel = (plus.taxel_positions - minus.taxel_positions) / (2 * h)  # (100, 22, 3)
        torch.testing.assert_close(res.taxel_jacobians[..., j], d_taxel, atol=1e-7, rtol=0)
        d_tool = (plus.tool_pose[:, :3, 3] - minus.tool_pose[:, :3, 3]) / (2 * h)
        torch.testing.assert_close(res.tool_jacobian[:, :3, j], d_tool, atol=1e-7, rtol=0)
        # angular part: dR R^T = [w]x
        R = res.tool_pose[:, :3, :3]
        dR = (plus.tool_pose[:, :3, :3] - minus.tool_pose[:, :3, :3]) / (2 * h)
        W = dR @ R.transpose(1, 2)
        omega = torch.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], dim=-1)
        torch.testing.assert_close(res.tool_jacobian[:, 3:, j], omega, atol=1e-7, rtol=0)


def test_any_batch_shape_float32_and_taxel_subsets():
    q64 = torch.from_numpy(random_q(24, seed=5))
    ref = BatchedKinematics(dtype=torch.float64)(q64)
    res = BatchedKinematics(dtype=torch.float32)(q64.float().reshape(2, 3, 4, 7), taxels=[0, 10, 21])
    assert res.taxel_jacobians.shape == (2, 3, 4, 3, 3, 7)
    assert res.tool_pose.dtype == torch.float32 and res.tool_pose.shape == (2, 3, 4, 4, 4)
    torch.testing.assert_close(res.taxel_positions.reshape(24, 3, 3).double(), ref.taxel_positions[:, [0, 10, 21]],
                               atol=2e-6, rtol=0)
    torch.testing.assert_close(res.taxel_jacobians.reshape(24, 3, 3, 7).double(), ref.taxel_jacobians[:, [0, 10, 21]],
                               atol=2e-6, rtol=0)
    single = BatchedKinematics(dtype=torch.float64)(q64[0])
    assert single.tool_pose.shape == (4, 4)
    torch.testing.assert_close(single.tool_pose, ref.tool_pose[0])


def test_lean_evaluation_for_rollouts_gives_the_same_pads_and_omits_what_was_not_asked():
    """Planner rollouts ask only for the tool pose and a few pads' rows (links=False, tool_jacobian=False)."""
    q = torch.from_numpy(random_q(50, seed=9))
    kin = BatchedKinematics(dtype=torch.float64)
    full = kin(q)
    lean = kin(q, taxels=[16, 2, 9], links=False, tool_jacobian=False)
    assert lean.link_poses is None and lean.tool_jacobian is None
    torch.testing.assert_close(lean.tool_pose, full.tool_pose, atol=0, rtol=0)
    for name in ("taxel_positions", "taxel_normals", "taxel_jacobians"):
        torch.testing.assert_close(getattr(lean, name), getattr(full, name)[:, [16, 2, 9]], atol=1e-12, rtol=0)


@pytest.mark.parametrize("bad", [torch.zeros(6), torch.zeros(3, 8), torch.zeros(())])
def test_wrong_shapes_are_refused(bad):
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 7\)"):
        BatchedKinematics()(bad)
    with pytest.raises(ValueError, match="shape"):
        Kinematics().compute(bad.numpy())


def test_batched_refuses_integer_configurations():
    with pytest.raises(ValueError, match="floating point"):
        BatchedKinematics()(torch.zeros(7, dtype=torch.int64))


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_nan_and_inf_are_refused_whatever_the_limit_policy(value):
    q = torch.zeros(5, 7, dtype=torch.float64)
    q[2, 3] = value
    for mode in ("raise", "clamp", "ignore"):
        with pytest.raises(ValueError, match="NaN/inf in \\['joint_4'\\]"):
            BatchedKinematics(dtype=torch.float64, limits=mode)(q)
    with pytest.raises(ValueError, match="NaN/inf"):
        Kinematics().compute(q[2].numpy())


def test_configurations_beyond_limits_raise_clamp_or_are_ignored_as_documented():
    q = torch.zeros(7, dtype=torch.float64)
    q[1] = 2.5  # joint_2 hard limit is 2.41
    with pytest.raises(ValueError, match="joint_2 = 2.5000 rad is beyond its limit"):
        BatchedKinematics(dtype=torch.float64)(q)
    with pytest.raises(ValueError, match="joint_2"):
        Kinematics().tool_pose(q.numpy())
    clamped = BatchedKinematics(dtype=torch.float64, limits="clamp")(q).tool_pose
    at_limit = q.clone()
    at_limit[1] = 2.41
    torch.testing.assert_close(clamped, BatchedKinematics(dtype=torch.float64)(at_limit).tool_pose)
    torch.testing.assert_close(Kinematics(limits="clamp").tool_pose(q.numpy()), clamped.numpy())
    ignored = BatchedKinematics(dtype=torch.float64, limits="ignore")(q).tool_pose
    assert not torch.allclose(ignored, clamped)
    # continuous joints have no hard limit: any finite angle is valid
    q_cont = torch.zeros(7, dtype=torch.float64)
    q_cont[0] = 10.0
    BatchedKinematics(dtype=torch.float64)(q_cont)


def test_unknown_limit_mode_is_refused():
    with pytest.raises(ValueError, match="limits must be one of"):
        BatchedKinematics(limits="wrap")(torch.zeros(7))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_batched_runs_on_the_gpu_and_agrees_with_the_cpu():
    q = torch.from_numpy(random_q(256, seed=9))
    cpu = BatchedKinematics(dtype=torch.float64)(q)
    gpu = BatchedKinematics(dtype=torch.float64, device="cuda")(q.cuda())
    for f in FIELDS:
        torch.testing.assert_close(getattr(gpu, f).cpu(), getattr(cpu, f), atol=1e-12, rtol=0)
