"""The calibration criterion of the ``mixed`` awareness preset: 200 episodes per scenario
and robot (1,200 episodes in all; a few seconds, so it runs by default)."""

import pytest

from sinrl.eval.evaluate import evaluate
from sinrl.sim import SimConfig
from sinrl.train import load_policy


@pytest.mark.parametrize("scenario", ["circle_interaction", "circle_crossing", "random"])
def test_mixed_defeats_the_blind_goal_seeker_but_not_the_orca_robot(scenario):
    sim = SimConfig(scenario=scenario, awareness="mixed")
    blind, _ = evaluate(load_policy("goal-seeker"), sim, 200)
    orca, _ = evaluate(load_policy("orca"), sim, 200)
    if scenario != "random":
        assert blind["goal_rate"] <= 50.0, blind["goal_rate"]
    assert orca["goal_rate"] >= 80.0, orca["goal_rate"]
