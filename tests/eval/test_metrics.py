"""Metrics on hand-made trajectories, and agreement with the simulator's own counters."""

from dataclasses import fields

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
                    np.array([goal]), np.array([0.3]), np.array([1.0]), np.array([[0.3]]),
                    np.array([[0.5]]), np.array([[[0.0, 0.0]]]), np.array([[0.5]]), [{}])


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


def merge(eps):
    arrays = [f.name for f in fields(Episodes) if f.name != "metrics"]
    return Episodes(**{f: np.concatenate([getattr(e, f) for e in eps]) for f in arrays},
                    metrics=[{}] * len(eps))


def test_outcome_rates():
    eps = [hand_made([0.0, 1.0], outcome=o) for o in ("goal", "goal", "collision", "timeout")]
    m = summarize(merge(eps))
    assert (m["goal_rate"], m["collision_rate"], m["timeout_rate"]) == (50.0, 25.0, 25.0)
    assert m["episodes"] == 4


def test_turning_side_counts_off_goal_steps_by_side():
    from sinrl.eval.metrics import turning_sides

    # heading +x at 1 m/s; the goal at (0, 5): 90 degrees to the left at every step
    ep = hand_made([0.0, 0.25, 0.5, 0.75], goal=(0.0, 5.0))
    ep.robot_vel[0, 1:4] = [1.0, 0.0]
    assert turning_sides(ep, 0) == (3, 0)
    ep.goal[0] = (0.0, -5.0)
    assert turning_sides(ep, 0) == (0, 3)
    ep.goal[0] = (5.0, 0.0)  # straight ahead: no off-goal step
    assert turning_sides(ep, 0) == (0, 0)


def test_obstacle_collisions_count_as_collisions_and_apart():
    outcomes = ("goal", "collision", "collision_obstacle", "collision_obstacle", "timeout")
    m = summarize(merge([hand_made([0.0, 1.0], outcome=o) for o in outcomes]))
    assert (m["goal_rate"], m["collision_rate"], m["timeout_rate"]) == (20.0, 60.0, 20.0)
    assert (m["collision_human_rate"], m["collision_obstacle_rate"]) == (20.0, 40.0)


def test_trajectory_metrics_agree_with_the_simulator_counters():
    env = make_vec_env("circle_crossing", 4, seed=2)
    ep = collect_episodes(env, GoalSeekingPolicy(speed=0.5), 12)
    for k in range(12):
        assert proxemic_violations(ep, k) == ep.metrics[k]["proxemic_violations"]
        assert distance_ratio(ep, k, 0.3) == pytest.approx(ep.metrics[k]["distance_ratio"])


def crossing(robot_y: float, human_first: bool):
    """The robot drives along x through the origin; a human walks along y and reaches the
    origin before (``human_first``) or after the robot: it passes behind or in front."""
    n, s = 40, 200
    t = np.arange(n + 1) * 0.25
    rp = np.full((1, s + 1, 2), np.nan)
    rp[0, : n + 1] = np.stack([-2.5 + 0.5 * t, np.full(n + 1, robot_y)], -1)
    rv = np.full_like(rp, np.nan)
    rv[0, : n + 1] = [0.5, 0.0]
    offset = 1.0 if human_first else -1.0  # the human crosses y = robot_y 2 s early / late
    hp = np.full((1, s + 1, 1, 2), np.nan)
    hp[0, : n + 1, 0] = np.stack([np.zeros(n + 1), robot_y - 2.5 + offset + 0.5 * t], -1)
    hv = np.full_like(hp, np.nan)
    hv[0, : n + 1, 0] = [0.0, 0.5]
    return Episodes(rp, rv, hp, hv, np.array([n]), np.array(["goal"]), np.array([[9.0, 0.0]]),
                    np.array([0.3]), np.array([1.0]), np.array([[0.3]]), np.array([[0.5]]),
                    np.array([[[0.0, 9.0]]]), np.array([[0.5]]), [{}])


def test_passing_behind_and_in_front():
    from sinrl.eval.metrics import behaviour, encounter_list

    behind = crossing(0.0, human_first=True)  # the human is past: the robot goes behind it
    ((human, t, passed_behind),) = encounter_list(behind, 0)
    assert human == 0 and passed_behind and 15 <= t <= 25
    assert not encounter_list(crossing(0.0, human_first=False), 0)[0][2]
    stats = behaviour(behind)
    assert stats["encounters"] == 1 and stats["pass_behind_rate"] == 100.0
    assert stats["speed_near_humans"] == pytest.approx(0.5)  # v_pref 1, speed 0.5


def test_far_humans_are_no_encounter():
    from sinrl.eval.metrics import behaviour

    far = crossing(0.0, human_first=True)
    far.human_pos[0, :, 0, 0] = 6.0  # walks along x = 6, never close
    stats = behaviour(far)
    assert stats["encounters"] == 0 and np.isnan(stats["pass_behind_rate"])
    assert np.isnan(stats["speed_near_humans"]) and stats["speed_away"] == pytest.approx(0.5)
