"""Static obstacles: geometry, the walled scenes, the robot's collision with a wall."""

import numpy as np
import pytest

from sinrl.sim import OBSTACLE, CrowdSim, SimConfig, get_scenario
from sinrl.sim.obstacles import (
    as_polygon,
    clearance,
    nearest_points,
    pack,
    point_in_polygon,
    segment_distance,
)
from sinrl.sim.scenarios import scenario_obstacles

WALLED = ("corridor", "doorway", "room")


def test_pack_follows_rvo2_conventions():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # counter-clockwise
    wall = np.array([[3.0, 0.0], [3.0, 2.0]])
    notch = np.array([[0.0, 5.0], [2.0, 5.0], [1.0, 5.5], [2.0, 6.0], [0.0, 6.0]])
    p = pack([square, wall, notch], 14)
    assert p.next[:4].tolist() == [1, 2, 3, 0] and p.prev[:4].tolist() == [3, 0, 1, 2]
    assert p.next[4:6].tolist() == [5, 4]  # a segment: two edges, both ends convex
    assert p.convex[:6].all()
    assert p.convex[6:11].tolist() == [True, True, False, True, True]  # the notch's dent
    np.testing.assert_allclose(p.direction[0], [1.0, 0.0])
    assert p.polygon[:11].tolist() == [0] * 4 + [1] * 2 + [2] * 5
    assert (p.next[11:] == -1).all() and (p.polygon[11:] == -1).all()
    with pytest.raises(ValueError, match="do not fit"):
        pack([square, wall], 5)
    with pytest.raises(ValueError, match="equal consecutive"):
        as_polygon([[0, 0], [0, 0], [1, 1]])


def test_segment_distance_and_crossing():
    assert segment_distance(0, 0, 2, 0, 1, -1, 1, 1) == 0.0  # they cross
    assert segment_distance(0, 0, 2, 0, 3, 1, 3, -1) == pytest.approx(1.0)
    assert segment_distance(0, 0, 1, 0, 2, 2, 3, 3) == pytest.approx(np.hypot(1, 2))


def test_nearest_points_per_polygon():
    p = pack([np.array([[-5.0, 1.0], [5.0, 1.0]]),
              np.array([[2.0, -2.0], [3.0, -2.0], [3.0, -1.0], [2.0, -1.0]])], 6)
    out = np.empty((1, 3, 3))
    nearest_points(np.zeros((1, 2)), p.vertex[None], p.next[None], p.polygon[None], 3, out)
    np.testing.assert_allclose(out[0, 0], [0.0, 1.0, 1.0])
    np.testing.assert_allclose(out[0, 1], [2.0, -1.0, np.sqrt(5.0)])
    assert out[0, 2, 2] == np.inf  # a slot no polygon fills


@pytest.mark.parametrize("scenario", WALLED)
def test_starts_and_goals_are_clear_of_the_walls(scenario):
    config = SimConfig(scenario=scenario)
    polygons = scenario_obstacles(config)
    sim = CrowdSim(config, 50)
    sim.seed(list(range(50)))
    sim.reset()
    s = sim.state
    for e in range(50):
        for p in (*s.pos[e], *s.goal[e]):
            assert clearance(p, polygons) >= 0.5 - 1e-9
    assert get_scenario(scenario).obstacles is not None


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def crosses(p, q, a, b):
    """Whether each move ``p -> q`` ``(M, 2)`` crosses or touches the edge ``a b``."""
    d1, d2 = _cross(b - a, p - a), _cross(b - a, q - a)
    d3, d4 = _cross(q - p, a - p), _cross(q - p, b - p)
    return (d1 * d2 <= 0.0) & (d3 * d4 <= 0.0)


def test_crosses_is_the_geometry_of_segment_distance():
    rng = np.random.default_rng(0)
    p, q = rng.uniform(-2, 2, (400, 2)), rng.uniform(-2, 2, (400, 2))
    a, b = np.array([-1.0, 0.3]), np.array([1.2, -0.4])
    want = [segment_distance(*x, *y, *a, *b) == 0.0 for x, y in zip(p, q, strict=True)]
    assert crosses(p, q, a, b).tolist() == want


@pytest.mark.parametrize("model", ["orca", "sfm"])
@pytest.mark.parametrize("scenario", WALLED)
def test_humans_never_cross_a_wall(scenario, model):
    # 10,000 human-steps or more: 50 envs x 200 steps, humans sent on at their goals
    config = SimConfig(scenario=scenario, human_model=model, respawn=True)
    polygons = scenario_obstacles(config)
    edges = [(a, b) for poly in polygons for a, b in zip(poly, np.roll(poly, -1, axis=0),
                                                          strict=True)]
    sim = CrowdSim(config, 50)
    sim.seed(list(range(50)))
    sim.reset()
    stand = np.zeros((50, 2))
    for _ in range(200):
        before = sim.state.pos[:, 1:].copy()
        sim.step(stand)
        after = sim.state.pos[:, 1:]
        for a, b in edges:
            assert not crosses(before.reshape(-1, 2), after.reshape(-1, 2), a, b).any(), \
                f"a human crossed the wall {a} -> {b}"
    # every start is outside every polygon, so no crossing means never inside one
    assert not any(point_in_polygon(p, poly) for p in sim.state.pos[:, 1:].reshape(-1, 2)
                   for poly in polygons)


def test_a_robot_driving_into_a_wall_collides():
    # the corridor's walls are 1.5 m either side of its axis: turn left and drive
    sim = CrowdSim(SimConfig(scenario="corridor", n_agents=1), 1)
    sim.seed([0])
    sim.reset()
    sim.state.pos[0, 0] = (0.0, 0.0)
    sim.state.heading[0] = np.pi / 2
    sim.state.v_pref[0, 0] = 1.0
    events = [int(sim.step(np.array([[1.0, 0.0]]))[0]) for _ in range(6)]
    # 1.2 m to the wall's contact (1.5 - r) at 0.25 m a step: the fifth step touches it
    assert events[:4] == [0, 0, 0, 0] and events[4] == OBSTACLE


def test_the_open_scenarios_have_no_obstacles():
    for name in ("circle_crossing", "circle_interaction", "random"):
        sim = CrowdSim(SimConfig(scenario=name), 2)
        assert sim.state.obstacle_vertex.shape == (2, 0, 2)
        assert sim.state.n_polygons == 0


def test_a_state_handed_out_before_a_reset_keeps_its_obstacles():
    # the obstacle arrays are shared between the step's copies and replaced at reset
    sim = CrowdSim(SimConfig(scenario="room"), 2)
    sim.seed([0, 1])
    sim.reset()
    before = sim.state
    sim.step(np.zeros((2, 2)))
    assert sim.state.obstacle_vertex is before.obstacle_vertex  # not copied by the step
    kept = before.obstacle_vertex.copy()
    sim.reset([1])
    assert sim.state.obstacle_vertex is not before.obstacle_vertex
    np.testing.assert_array_equal(before.obstacle_vertex, kept)
