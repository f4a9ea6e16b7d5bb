"""Scripted experts succeed in >= 9 of 10 seeded episodes of their task; random play rarely does.

Episodes run without the camera (success and progress are ground truth from the physics), 10 seeds each.
"""

from __future__ import annotations

import numpy as np
import pytest

from tactic_data.sim import TacticEnv, evaluate, make_expert

TASKS = ["maze", "side_rollover", "limb_repositioning"]
SEEDS = range(10)


@pytest.fixture(scope="module", params=TASKS)
def env(request):
    e = TacticEnv(request.param)
    yield e
    e.close()


@pytest.mark.slow
def test_expert_succeeds_in_9_of_10_seeded_episodes(env):
    result = evaluate(env, "expert", SEEDS)
    assert result["episodes"] == 10
    assert result["successes"] >= 9, result["seeds_failed"]
    for ep in result["episodes_detail"]:
        if ep["success"]:  # succeeded means the task's own condition held, not a timeout
            assert ep["seconds"] < env.task_cfg.episode_seconds


@pytest.mark.slow
def test_maze_expert_leans_on_the_wall_with_its_pads():
    """3d_maze: whole-arm contact is part of the task: the expert's pads touch the wall (> 1 N) in most
    episodes, the force is regulated (peaks stay moderate, few control steps above F_safe)."""
    e = TacticEnv("maze")
    touched, peaks, violations = 0, [], []
    for seed in SEEDS:
        obs, _ = e.reset(seed=seed)
        expert = make_expert(e)
        peak = 0.0
        done = False
        while not done:
            obs, _, terminated, truncated, _ = e.step(expert(obs))
            done = terminated or truncated
            peak = max(peak, float(np.max(obs["tactile"])))
        assert obs["success"], seed
        touched += peak > 1.0
        peaks.append(peak)
        violations.append(e.violations)
    e.close()
    assert touched >= 7, peaks
    assert np.median(peaks) < e.task_cfg.f_safe, peaks  # leaning, not ramming
    assert sum(violations) <= 10, violations  # of ~1750 control steps in all


@pytest.mark.slow
def test_random_play_rarely_succeeds(env):
    result = evaluate(env, "random", SEEDS)
    assert result["episodes"] == 10
    assert result["successes"] <= 2, result["seeds_failed"]


def test_evaluate_refuses_an_unknown_policy():
    e = TacticEnv("maze")
    with pytest.raises(ValueError, match="policy must be one of"):
        evaluate(e, "greedy", [0])
    e.close()
