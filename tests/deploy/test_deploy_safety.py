"""The safety projection QP against a reference solver, and its contract on bad input."""

from __future__ import annotations

import numpy as np
import proxsuite
import pytest
import torch

from tactic_deploy.safety import SafetyProjector, project_actions


def _reference(u: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    if A.shape[0] == 0:
        return u
    res = proxsuite.proxqp.dense.solve(H=np.eye(7), g=-u, C=A, l=np.full(A.shape[0], -1e20), u=b,
                                       eps_abs=1e-12, eps_rel=0.0, max_iter=10_000)
    assert res.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    return res.x


def test_projection_matches_proxsuite_on_10000_random_instances():
    rng = np.random.default_rng(0)
    n_instances, worst, checked = 10_000, 0.0, 0
    for K in range(7):  # every instance has its own rows, bounds and nominal action; one call per K
        P = n_instances // 7 + (K < n_instances % 7)
        A = rng.normal(size=(P, K, 7))
        b = rng.normal(scale=0.5, size=(P, K))
        u = rng.normal(size=(P, 1, 7))
        ours, info = project_actions(torch.tensor(u), torch.tensor(A), torch.tensor(b), eps=1e-10)
        ours = ours.numpy()[:, 0]
        assert not info.any_infeasible
        for i in range(P):
            ref = _reference(u[i, 0], A[i], b[i])
            worst = max(worst, float(np.abs(ours[i] - ref).max()))
        if K:
            assert float(np.einsum("pkj,pj->pk", A, ours).__sub__(b).max()) <= 1e-8
        checked += P
    assert checked == n_instances
    assert worst <= 1e-6, worst


def test_batched_projection_equals_one_by_one():
    rng = np.random.default_rng(1)
    A, b = rng.normal(size=(6, 7)), rng.normal(scale=0.3, size=6)
    u = rng.normal(size=(4, 25, 7))
    batched, info = project_actions(torch.tensor(u), torch.tensor(A), torch.tensor(b), eps=1e-10)
    assert batched.shape == (4, 25, 7) and info.active_set.shape == (4, 25)
    for idx in [(0, 0), (1, 7), (3, 24)]:
        ref = _reference(u[idx], A, b)
        np.testing.assert_allclose(batched[idx].numpy(), ref, atol=1e-6)


def test_default_ridge_satisfies_constraints_within_what_the_ridge_implies():
    rng = np.random.default_rng(2)
    for K in range(1, 7):
        A = torch.tensor(rng.normal(size=(K, 7)))
        b = torch.tensor(rng.normal(scale=0.5, size=K))
        u = torch.tensor(rng.normal(size=(800, 7)))
        proj, info = project_actions(u, A, b)  # eps = 1e-4
        # Active rows miss by eps * lambda; lambda = (A Aᵀ)⁻¹ (A u - b) is bounded by the distance moved.
        moved = (proj - u).norm(dim=-1)
        sigma_min = torch.linalg.svdvals(A).min()
        bound = 1e-4 * moved / sigma_min + 1e-8
        viol = (proj @ A.T - b).clamp_min(0).amax(-1)
        assert bool((viol <= bound).all()), float((viol - bound).max())
        assert not info.any_infeasible


def test_feasible_actions_are_left_alone_and_float32_works():
    A = torch.tensor([[1.0, 0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0, 0]])
    b = torch.tensor([-0.1, 0.2])
    u = torch.tensor([[-0.5, 0.0, 0.3, 0, 0, 0, 0],  # feasible: unchanged
                      [0.4, 0.5, 0.0, 0, 0, 0, 0]])  # both rows violated: clipped onto the corner
    proj, info = project_actions(u, A, b)
    torch.testing.assert_close(proj[0], u[0])
    torch.testing.assert_close(proj[1], torch.tensor([-0.1, 0.2, 0.0, 0, 0, 0, 0]), atol=1e-4, rtol=0)
    assert info.moved.tolist() == [False, True]
    assert info.active_set.tolist() == [0, 3]


def test_contradictory_rows_fall_back_to_least_violation_and_are_flagged():
    # x0 <= -1 and -x0 <= -1 (x0 >= 1) cannot both hold.
    A = torch.zeros(2, 7, dtype=torch.float64)
    A[0, 0], A[1, 0] = 1.0, -1.0
    b = torch.tensor([-1.0, -1.0], dtype=torch.float64)
    proj, info = project_actions(torch.zeros(3, 7, dtype=torch.float64), A, b)
    assert bool(info.infeasible.all())
    assert torch.isfinite(proj).all()
    assert float(info.max_violation.max()) <= 2.0 + 1e-6  # no worse than the least-violation point


def test_no_constraints_is_identity():
    u = torch.randn(10, 7)
    proj, info = project_actions(u, torch.zeros(0, 7), torch.zeros(0))
    torch.testing.assert_close(proj, u)
    assert info.n_constraints == 0 and not info.moved.any()


@pytest.mark.parametrize("A, b, match", [
    (torch.zeros(2, 6), torch.zeros(2), r"\(K, 7\)"),
    (torch.zeros(2, 7), torch.zeros(3), r"bounds b"),
    (torch.zeros(3, 2, 7), torch.zeros(3, 3), r"bounds b"),
    (torch.zeros(7, 7), torch.zeros(7), r"at most 6"),
    (torch.full((1, 7), float("nan")), torch.zeros(1), r"NaN"),
])
def test_bad_constraints_are_rejected_with_a_clear_error(A, b, match):
    with pytest.raises(ValueError, match=match):
        SafetyProjector(A, b)


def test_bad_action_shape_is_rejected():
    with pytest.raises(ValueError, match=r"\(\.\.\., 7\)"):
        project_actions(torch.zeros(5, 6), torch.zeros(1, 7), torch.zeros(1))
