"""The spring model of the active force cost: compression recursion and pushing into / away from a wall."""

from __future__ import annotations

import numpy as np
import torch

from tactic_data.robot import N_TAXELS
from tactic_deploy.config import ControllerConfig, MPPIConfig
from tactic_deploy.costs import ActiveForceCost
from tactic_deploy.mppi import MPPI
from tactic_deploy.spring import contact_segments, fit_stiffness, propagate_compression


def test_closed_form_matches_the_recursion():
    rng = np.random.default_rng(0)
    dx = torch.tensor(rng.normal(scale=0.003, size=(50, 8, 4)))
    delta0 = torch.tensor([0.0, 0.002, 0.01, 0.005])
    ref = torch.empty_like(dx)
    d = delta0.clone().expand(50, 4)
    for i in range(8):
        d = torch.clamp(d + dx[:, i], min=0.0)
        ref[:, i] = d
    torch.testing.assert_close(propagate_compression(delta0, dx), ref)


def _planner_with_contact(pad: int, force: float):
    cfg = MPPIConfig(dtype="float64")
    planner = MPPI(cfg, ControllerConfig(costs=["active_force"]))
    q = np.array([0.1, 0.5, -0.2, 1.6, 0.3, 0.8, 1.0])
    forces = np.zeros(N_TAXELS)
    forces[pad] = force
    return planner, planner.observe(q, forces, None)


def test_pushing_a_pad_into_the_wall_raises_the_predicted_force_and_moving_away_lowers_it():
    planner, ctx = _planner_with_contact(pad=9, force=12.0)
    row = ctx.contacts.normal_rows[0]
    direction = row / row.norm() ** 2 * 0.05  # joint velocity moving the pad 5 cm/s along its normal
    u = torch.stack([direction, -direction, torch.zeros(7, dtype=torch.float64)])[:, None].expand(3, 8, 7)
    rollout = planner.roll_out(ctx, u)
    term = next(t for t in planner.terms if isinstance(t, ActiveForceCost))
    F = term.predicted_forces(rollout, ctx)[..., 0]  # (3, H)
    f0 = 12.0
    assert bool((F[0].diff() > 0).all()) and float(F[0, 0]) > f0  # into the wall: force grows every step
    assert bool((F[1].diff() <= 0).all()) and float(F[1, 0]) < f0  # away: force falls (to zero)
    assert float(F[1, -1]) == 0.0
    torch.testing.assert_close(F[2], torch.full_like(F[2], f0))  # standing still keeps the measured force
    # And the cost prices it: pushing past F_safe costs, backing off costs nothing.
    cost = term.evaluate(rollout, ctx).per_step.sum(-1)
    assert float(cost[0]) > 0 and float(cost[1]) == 0.0


def test_fit_recovers_a_known_stiffness():
    rng = np.random.default_rng(0)
    k_true, rises, comps = 1500.0, [], []
    for _ in range(20):
        delta = np.cumsum(np.abs(rng.normal(0.0005, 0.0002, 30)))
        rises.append(k_true * delta + rng.normal(0, 0.3, 30))
        comps.append(delta)
    fit = fit_stiffness(rises, comps, f_min=2.0)
    assert abs(fit.k_spr - k_true) / k_true < 0.02 and fit.r2 > 0.99


def test_contact_segments():
    f = np.array([0, 3, 4, 5, 0, 0, 2.5, 0, 6, 7, 8, 9])
    assert contact_segments(f, 2.0) == [(1, 4), (8, 12)]
