import math

import numpy as np
import pytest

from sinrl.sim import SCENARIOS, SimConfig, get_scenario, sample_layout
from sinrl.sim.scenarios import (
    ANGLE_JITTER,
    GOAL_JITTER,
    MIN_START_GOAL,
    RADIUS_JITTER,
    fitted_arena,
)


def layouts(scenario, n=None, count=200, seed=0):
    # the scenario's arena rule (it never shrinks an arena; the open scenarios need it only
    # far beyond 14 agents, a 3 m corridor already at 13)
    cfg = fitted_arena(SimConfig(scenario=scenario, n_agents=n))
    rng = np.random.default_rng(seed)
    return cfg, [sample_layout(cfg, rng) for _ in range(count)]


def pairwise_min(points):
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    return np.min(d + np.eye(len(points)) * 1e9)


def check_common(cfg, lay):
    n = cfg.agents
    assert lay.start.shape == lay.goal.shape == (n, 2)
    lo, hi = cfg.v_pref_range
    # a recorded scene's humans walk at their recorded speeds
    drawn = lay.v_pref[:1] if get_scenario(cfg.scenario).recorded else lay.v_pref
    assert np.all((drawn >= lo) & (drawn <= hi)) and np.all(lay.v_pref > 0)
    plo, phi = cfg.proxemic_range
    assert lay.proxemic[0] == 0.0
    assert np.all((lay.proxemic[1:] >= plo) & (lay.proxemic[1:] <= phi))


def test_circle_interaction_geometry():
    cfg, lays = layouts("circle_interaction")
    for lay in lays:
        check_common(cfg, lay)
        r = np.linalg.norm(lay.start, axis=1)
        assert np.all(np.abs(r - 4.0) <= RADIUS_JITTER + 1e-9)
        np.testing.assert_allclose(lay.goal, -lay.start)
        # the slots are evenly spaced up to the jitter: sorted angles differ by 2 pi / 8
        ang = np.sort(np.mod(np.arctan2(lay.start[:, 1], lay.start[:, 0]), 2 * math.pi))
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * math.pi]))
        assert np.all(np.abs(gaps - 2 * math.pi / 8) <= 2 * ANGLE_JITTER + 1e-9)
    # the robot is put on every slot in turn
    robot_slots = {int(np.round(np.mod(np.arctan2(lay.start[0, 1], lay.start[0, 0]),
                                       2 * math.pi) / (2 * math.pi / 8))) % 8 for lay in lays}
    assert robot_slots == set(range(8))


def test_circle_crossing_geometry():
    cfg, lays = layouts("circle_crossing")
    for lay in lays:
        check_common(cfg, lay)
        np.testing.assert_allclose(np.linalg.norm(lay.start, axis=1), 4.0)
        assert np.all(np.abs(lay.goal + lay.start) <= GOAL_JITTER + 1e-9)
        assert pairwise_min(lay.start) >= 1.0
        assert pairwise_min(lay.goal) >= 1.0


def test_random_geometry():
    cfg, lays = layouts("random")
    for lay in lays:
        check_common(cfg, lay)
        assert np.all(np.abs(lay.start) <= 5.0) and np.all(np.abs(lay.goal) <= 5.0)
        assert np.all(np.linalg.norm(lay.goal - lay.start, axis=1) >= MIN_START_GOAL)
        assert pairwise_min(lay.start) >= 1.0
        assert pairwise_min(lay.goal) >= 1.0


def test_default_agent_counts():
    assert SimConfig(scenario="circle_interaction").agents == 8
    assert SimConfig(scenario="circle_crossing").agents == 8
    assert SimConfig(scenario="random").agents == 10


@pytest.mark.parametrize("scenario", list(SCENARIOS))  # every registered scenario
@pytest.mark.parametrize("n", [2, 3, 14])
def test_any_agent_count(scenario, n):
    cfg, lays = layouts(scenario, n=n, count=10)
    for lay in lays:
        check_common(cfg, lay)


def test_same_generator_state_same_layout():
    cfg = SimConfig(scenario="random")
    a = sample_layout(cfg, np.random.default_rng(5))
    b = sample_layout(cfg, np.random.default_rng(5))
    np.testing.assert_array_equal(a.start, b.start)
    np.testing.assert_array_equal(a.proxemic, b.proxemic)


def test_infeasible_layout_raises():
    cfg = SimConfig(scenario="circle_crossing", n_agents=40)
    with pytest.raises(ValueError, match="cannot place 40 agents"):
        sample_layout(cfg, np.random.default_rng(0))
