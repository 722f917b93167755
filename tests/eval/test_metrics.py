"""Metrics on hand-made trajectories, and agreement with the simulator's own counters."""

import numpy as np
import pytest

from sinrl.envs import make_vec_env
from sinrl.eval import Episodes, collect_episodes
from sinrl.eval.metrics import distance_ratio, proxemic_violations, summarize
from sinrl.policies import GoalSeekingPolicy


def hand_made(robot_x, human=(2.0, 0.0), outcome="goal", goal=(4.3, 0.0)):
    """One episode: the robot moves along x through ``robot_x``; one static human."""
    n = len(robot_x) - 1
    s = 200
    rp = np.full((1, s + 1, 2), np.nan)
    rp[0, : n + 1, 0] = robot_x
    rp[0, : n + 1, 1] = 0.0
    hp = np.full((1, s + 1, 1, 2), np.nan)
    hp[0, : n + 1, 0] = human
    vel = np.zeros_like(rp)
    return Episodes(rp, vel, hp, np.zeros_like(hp), np.array([n]), np.array([outcome]),
                    np.array([goal]), np.array([0.3]), np.array([[0.3]]), np.array([[0.5]]),
                    np.array([[[0.0, 0.0]]]), [{}])


def test_pv_counts_entries_not_steps():
    # gap = |x - 2| - 0.6 ; zone 0.5 -> inside when |x - 2| < 1.1
    ep = hand_made([0.0, 0.5, 1.0, 1.5, 2.0, 3.5, 2.5, 4.0])
    # steps 1..7: x = .5 out, 1 in (enter), 1.5 in, 2 in, 3.5 out, 2.5 in (enter), 4 out
    assert proxemic_violations(ep, 0) == 2


def test_zone_occupied_at_the_first_step_counts_once():
    ep = hand_made([1.2, 1.3, 1.4, 1.5])
    assert proxemic_violations(ep, 0) == 1


def test_distance_ratio_of_a_straight_and_a_detour_path():
    straight = hand_made([0.0, 1.0, 2.0, 3.0, 4.0], human=(9.0, 9.0))
    assert distance_ratio(straight, 0, goal_tolerance=0.3) == pytest.approx(4.0 / 4.0)
    detour = hand_made([0.0, 2.0, 0.0, 2.0, 4.0], human=(9.0, 9.0))
    assert distance_ratio(detour, 0, goal_tolerance=0.3) == pytest.approx(8.0 / 4.0)


def test_outcome_rates():
    eps = [hand_made([0.0, 1.0], outcome=o) for o in ("goal", "goal", "collision", "timeout")]
    merged = Episodes(*[np.concatenate([getattr(e, f) for e in eps]) for f in (
        "robot_pos", "robot_vel", "human_pos", "human_vel", "length", "outcome", "goal",
        "robot_radius", "human_radius", "proxemic_radius", "human_goal")], [{}] * 4)
    m = summarize(merged)
    assert (m["goal_rate"], m["collision_rate"], m["timeout_rate"]) == (50.0, 25.0, 25.0)
    assert m["episodes"] == 4


def test_trajectory_metrics_agree_with_the_simulator_counters():
    env = make_vec_env("circle_crossing", 4, seed=2)
    ep = collect_episodes(env, GoalSeekingPolicy(speed=0.5), 12)
    for k in range(12):
        assert proxemic_violations(ep, k) == ep.metrics[k]["proxemic_violations"]
        assert distance_ratio(ep, k, 0.3) == pytest.approx(ep.metrics[k]["distance_ratio"])
