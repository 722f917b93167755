"""tools/returns.py: the return a policy collects, checked on a case worked out by hand."""

import importlib.util
from pathlib import Path

import pytest

from sinrl.envs.reward import reward_preset
from sinrl.policies import GoalSeekingPolicy
from sinrl.sim import SimConfig

_SPEC = importlib.util.spec_from_file_location(
    "returns", Path(__file__).parents[2] / "tools" / "returns.py")
returns = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(returns)


def test_a_robot_alone_driving_straight_collects_goal_plus_progress():
    """Alone on circle crossing the goal-seeker drives the 8 m to its goal: paper reward
    4 (goal) + 0.1 per metre of progress; the navigation preset charges 0.04 per step on top."""
    sim = SimConfig(scenario="circle_crossing", n_agents=1)
    paper = returns.returns(GoalSeekingPolicy(), sim, 16, reward=reward_preset("paper"))
    nav = returns.returns(GoalSeekingPolicy(), sim, 16, reward=reward_preset("navigation"))
    assert paper["goal_rate"] == nav["goal_rate"] == 100.0
    progress = 0.1 * (8.0 - sim.goal_tolerance)
    assert paper["return"] == pytest.approx(4.0 + progress, abs=0.05)
    assert nav["return"] == pytest.approx(paper["return"] - 0.04 * nav["steps"], abs=0.05)
    assert paper["discounted"] < paper["return"]
