"""The MPPI planner's contract: limits, nominal particle, warm start, safety holds, projection, costs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tactic_data.robot import N_TAXELS, gen3
from tactic_deploy.config import ControllerConfig, CostsConfig, MPPIConfig
from tactic_deploy.costs import COSTS, CostTerm
from tactic_deploy.mppi import MPPI, GoalPose
from tactic_deploy.rollout import ROLLOUTS
from tactic_deploy.sampling import SAMPLERS

Q = np.array([0.0, 0.4, 0.0, 1.8, 0.0, 0.9, 1.57])
FREE = np.zeros(N_TAXELS)


def _planner(**kw) -> MPPI:
    cfg = MPPIConfig(**kw)
    return MPPI(cfg, ControllerConfig())


def _goal(p: MPPI, xyz=(0.5, 0.1, 0.3)):
    return GoalPose(p._t(xyz), p._t(np.diag([1.0, -1.0, -1.0])))


def test_actions_stay_within_velocity_limits_and_finite_even_with_huge_noise():
    p = _planner(action_std=[50.0] * 7)
    lim = gen3.velocity_limits()
    for _ in range(5):
        r = p.plan(Q, FREE, _goal(p))
        assert not r.hold and r.actions.shape == (2, 7)
        assert np.isfinite(r.actions).all()
        assert (np.abs(r.actions) <= lim + 1e-6).all()


@pytest.mark.parametrize("q, forces, reason", [
    (Q, np.full(N_TAXELS, np.nan), "force reading"),
    (np.array([np.nan] * 7), FREE, "joint reading"),
    (None, FREE, "missing"),
    (Q, None, "missing"),
    (Q, np.zeros(5), "shapes"),
])
def test_bad_or_missing_readings_hold_and_say_why(q, forces, reason):
    p = _planner()
    r = p.plan(q, forces, _goal(p))
    assert r.hold and reason in r.reason
    assert (r.actions == 0).all()


def test_nan_cost_holds_and_names_the_term():
    p = _planner()

    class Broken:
        name, weight = "broken", 1.0

        def evaluate(self, rollout, ctx):
            from tactic_deploy.costs import TermCost

            c = torch.zeros(rollout.q.shape[:2], dtype=rollout.q.dtype)
            c[3, 2] = float("nan")
            return TermCost(per_step=c)

    p.terms.append(Broken())
    r = p.plan(Q, FREE, _goal(p))
    assert r.hold and "broken" in r.reason and (r.actions == 0).all()


def test_nominal_is_particle_zero_and_warm_start_shifts_by_m():
    p = _planner(seed=3)
    p.nominal = torch.linspace(-0.1, 0.1, 8 * 7, dtype=p.dtype).view(8, 7)
    before = p.nominal.clone()
    u = p.sample(p.observe(Q, FREE, _goal(p)))
    torch.testing.assert_close(u[0], before)  # the nominal sequence is one of the particles
    r = p.plan(Q, FREE, _goal(p))
    executed = torch.as_tensor(r.actions, dtype=p.dtype)
    m = p.cfg.execute
    # After planning, the stored nominal is the updated sequence shifted by m, last action repeated.
    assert p.nominal.shape == (8, 7)
    torch.testing.assert_close(p.nominal[-1], p.nominal[-1 - m])
    assert executed.shape == (m, 7)


def test_planner_moves_the_tool_towards_the_goal():
    """A pure kinematic loop (q += u dt): the tool gets much closer to a reachable goal."""
    from tactic_data.robot import Kinematics

    p = _planner(seed=0)
    kin = Kinematics(limits="ignore")
    q = Q.copy()
    goal_xyz = kin.tool_pose(Q + np.array([0.3, 0.2, 0.0, -0.3, 0.0, 0.2, 0.0]))[:3, 3]
    goal = GoalPose(p._t(goal_xyz))  # position only
    d0 = np.linalg.norm(kin.tool_pose(q)[:3, 3] - goal_xyz)
    for _ in range(40):
        r = p.plan(q, FREE, goal)
        q = q + r.actions.sum(0) * p.cfg.dt
    d1 = np.linalg.norm(kin.tool_pose(q)[:3, 3] - goal_xyz)
    assert d1 < 0.25 * d0, (d0, d1)


def test_projection_keeps_executed_actions_separating_from_hard_contacts():
    p = _planner(seed=1)
    forces = FREE.copy()
    forces[[12, 18]] = [35.0, 28.0]  # above F_safe = 20 N
    ctx = p.observe(Q, forces, _goal(p))
    r = p.plan(Q, forces, _goal(p))
    assert r.n_safe == 2 and r.projection["constraints"] == 2
    rows = ctx.contacts.normal_rows[ctx.contacts.safe].double().numpy()
    v = r.actions @ rows.T  # normal velocity of each safe pad, m/s (> 0 = into the object)
    assert (v <= -p.cfg.safety.v_sep + 1e-3).all(), v
    # Without the projection the same step is free to push (the ablation's other arm).
    p_off = _planner(seed=1)
    p_off.cfg.safety.enabled = False
    assert p_off.plan(Q, forces, _goal(p_off)).projection["constraints"] == 0


def test_per_term_costs_of_best_and_mean_particle_are_reported():
    p = _planner()
    r = p.plan(Q, FREE, _goal(p))
    assert set(r.terms_best) == set(ControllerConfig().costs) == set(r.terms_mean)
    assert r.terms_best["ee_pose"] > 0 and r.terms_mean["ee_pose"] >= 0
    assert abs(sum(r.terms_best.values()) - float(r.costs[r.best])) < 1e-3 * float(r.costs[r.best]) + 1e-6
    assert float(r.weights.sum()) == pytest.approx(1.0, abs=1e-5)


def test_joint_limit_violation_makes_steps_infeasible():
    p = _planner()
    ctx = p.observe(Q, FREE, None)
    u = torch.zeros(2, 8, 7, dtype=p.dtype)
    u[1, :, 1] = 1.39  # joint 2 driven far beyond its 2.41 rad limit within the horizon
    rollout = p.roll_out(ctx, u)
    rollout.q[1] = p._t([0, 2.6, 0, 0, 0, 0, 0])  # beyond J2's hard limit
    lim = next(t for t in p.terms if t.name == "joint_limits").evaluate(rollout, ctx)
    assert not lim.infeasible[0].any() and lim.infeasible[1].all()
    costs, _ = p.score(ctx, rollout)
    assert float(costs[1]) > 1000 * float(costs[0])


def test_registries_list_the_pluggable_parts():
    assert {"contact_aware", "gaussian"} <= set(SAMPLERS.names())
    assert "kinematic" in ROLLOUTS
    assert {"joint_limits", "self_collision", "ee_pose", "effort", "posture", "active_force"} <= set(COSTS.names())
    with pytest.raises(ValueError, match="unknown cost term 'nope'"):
        MPPI(MPPIConfig(), ControllerConfig(costs=["nope"]))


@pytest.mark.parametrize("kw, match", [
    ({"execute": 9}, "execute"), ({"dtype": "float16"}, "dtype"), ({"action_std": [0.1] * 6}, "action_std"),
    ({"temperature": 0.0}, "temperature"),
])
def test_bad_planner_config_is_rejected(kw, match):
    with pytest.raises(ValueError, match=match):
        MPPI(MPPIConfig(**kw))


def test_reset_with_an_episode_seed_replays_the_same_noise():
    p = _planner()
    ctx = p.observe(Q, FREE, _goal(p))
    p.reset(4)
    first = p.sample(ctx)
    p.sample(ctx)  # the generator moves on ...
    p.reset(4)  # ... and the same episode seed restarts it
    torch.testing.assert_close(p.sample(ctx), first)
    p.reset(5)
    assert not torch.equal(p.sample(ctx), first)


# ---- the world model's plug-in points: a latent rollout, a decoder cost, a terminal value and a
# two-fidelity rescorer register by name and the unchanged planner composes them from the config.
@ROLLOUTS.register("test_latent")
class _LatentRollout:
    def __init__(self, kinematics, dt):
        self.kinematic = ROLLOUTS.build("kinematic", kinematics, dt)

    def __call__(self, ctx, u):
        rollout = self.kinematic(ctx, u)  # analytic signals (tool pose, pads) stay kinematic
        z0 = ctx.extras["z"]  # the controller's encoded observation
        rollout.extras["z"] = z0 + torch.cumsum(u[..., :2] * 0.025, dim=1)  # stand-in latent dynamics (N, H, 2)
        return rollout


@COSTS.register("test_goal_latent")
class _GoalLatentCost(CostTerm):
    name = "test_goal_latent"  # weight from mppi.costs.extra.test_goal_latent

    def evaluate(self, rollout, ctx):
        from tactic_deploy.costs import TermCost

        return TermCost(per_step=(rollout.extras["z"] - ctx.extras["z_goal"]).square().sum(-1))


@COSTS.register("test_value")
class _TerminalValue:
    name, weight = "test_value", 0.1

    def __init__(self, costs, dtype, device):
        pass

    def evaluate(self, rollout, ctx):
        from tactic_deploy.costs import TermCost

        value = -(rollout.extras["z"][:, -1] - ctx.extras["z_goal"]).square().sum(-1)  # V(z_{t+H}, z_g)
        return TermCost(terminal=-value)  # the cost is −V at the horizon's end, no per-step part


def test_world_model_parts_plug_in_by_registry_without_touching_the_planner():
    from tactic_deploy.mppi import RESCORERS

    calls = []

    @RESCORERS.register("test_top_m")
    class TopM:
        def __call__(self, planner, ctx, u, rollout, costs):
            calls.append(costs.shape)
            out = costs.clone()
            out[torch.topk(-costs, 10).indices] -= 1.0  # re-scored by a (stand-in) full model
            return out

    ctl = ControllerConfig(name="wm", rollout="test_latent", costs=["effort", "test_goal_latent", "test_value"],
                           rescoring="test_top_m")
    with pytest.raises(ValueError, match="mppi.costs.extra.test_goal_latent.weight"):
        MPPI(MPPIConfig(), ctl)
    p = MPPI(MPPIConfig(costs=CostsConfig(extra={"test_goal_latent": {"weight": 2.0}})), ctl)
    assert next(t for t in p.terms if t.name == "test_goal_latent").weight == 2.0
    extras = {"z": p._t([0.0, 0.0]), "z_goal": p._t([0.05, -0.05])}
    r = p.plan(Q, FREE, None, extras)
    assert not r.hold and calls == [(p.cfg.n_particles,)]
    assert set(r.terms_best) == {"effort", "test_goal_latent", "test_value"}
    assert r.rollout.extras["z"].shape == (p.cfg.n_particles, p.cfg.horizon, 2)
    # The latent goal cost pulls the first two joints towards z_goal: their signs follow it.
    assert r.actions[:, 0].mean() > 0 and r.actions[:, 1].mean() < 0
