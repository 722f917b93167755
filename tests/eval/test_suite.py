"""Evaluation suites (sinrl.eval.suite) and evaluations that do not depend on the batch."""

import math

import numpy as np
import pytest

from sinrl.eval.evaluate import evaluate
from sinrl.eval.suite import SUITES, get_suite
from sinrl.sim import SimConfig
from sinrl.train import load_policy


def test_conditions_keep_the_callers_humans():
    base = SimConfig(awareness="invisible", human_model="sfm")
    for condition in get_suite("generalization"):
        sim = condition.sim(base)
        assert sim.awareness == "invisible" and sim.human_model == "sfm"
    names = {c.name: c.sim(base) for c in get_suite("generalization")}
    assert names["empty_180"].agents == 1
    assert names["empty_180"].variation.heading == (math.pi, math.pi)
    assert names["dense"].agents == 16 and names["dense"].circle_radius > 4.0


def test_unknown_suite_lists_the_valid_ones():
    with pytest.raises(ValueError, match="generalization"):
        get_suite("nope")
    assert "generalization" in SUITES


@pytest.mark.parametrize("condition", [c for c in get_suite("generalization")
                                       if c.name.startswith("empty")], ids=lambda c: c.name)
def test_the_goal_seeker_crosses_an_empty_room_from_any_heading(condition):
    metrics, _ = evaluate(load_policy("goal-seeker"), condition.sim(SimConfig()), 20, 0)
    assert metrics["goal_rate"] == 100.0


def test_metrics_do_not_depend_on_the_number_of_envs():
    policy = load_policy("goal-seeker")
    runs = [evaluate(policy, SimConfig(scenario="random"), 72, 3, n_envs=n)[0]
            for n in (1, 16, 64)]
    for m in runs[1:]:
        for key in ("goal_rate", "collision_rate", "timeout_rate", "pv"):
            assert m[key] == runs[0][key]
        np.testing.assert_allclose(m["dr_mean"], runs[0]["dr_mean"], rtol=1e-12)
    assert runs[2]["run"]["n_envs"] == 64 and runs[0]["run"]["episodes"] == 72


def test_an_evaluation_too_large_for_memory_is_refused_before_it_allocates():
    with pytest.raises(ValueError, match="GiB for their trajectories"):
        evaluate(load_policy("goal-seeker"), SimConfig(), 10**9, 0)
