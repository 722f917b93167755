"""Batched ORCA against RVO2 (pyrvo) as the oracle."""

import numpy as np
import pytest

from sinrl.sim import CrowdSim, SimConfig
from sinrl.sim.obstacles import clearance, pack
from sinrl.sim.orca import _obstacle_neighbors, agent_velocity, orca_velocities

pyrvo = pytest.importorskip("pyrvo")

DT, NEIGHBOR_DIST, MAX_NEIGHBORS, HORIZON = 0.25, 10.0, 10, 5.0


def no_obstacles(n_env):
    """The obstacle arguments of an obstacle-free batch (``V = 0``)."""
    return (np.zeros((n_env, 0, 2)), np.zeros((n_env, 0), np.int64),
            np.zeros((n_env, 0), np.int64), np.zeros((n_env, 0), np.bool_),
            np.zeros((n_env, 0, 2)), HORIZON)


def packed_obstacles(polygons, n_env):
    """The obstacle arguments of ``n_env`` copies of ``polygons``."""
    one = pack(polygons, sum(len(p) for p in polygons))
    rep = [np.repeat(getattr(one, k)[None], n_env, axis=0)
           for k in ("vertex", "next", "prev", "convex", "direction")]
    return (*rep, HORIZON)


def random_scenes(rng, n_env, n, min_gap):
    """Random positions at least ``min_gap`` apart, velocities, preferred velocities, speeds."""
    pos = np.empty((n_env, n, 2))
    for e in range(n_env):
        k = 0
        while k < n:
            p = rng.uniform(-3.5, 3.5, 2)
            if k == 0 or np.min(np.linalg.norm(pos[e, :k] - p, axis=1)) >= min_gap:
                pos[e, k] = p
                k += 1
    vel = rng.uniform(-0.7, 0.7, (n_env, n, 2))
    pref = rng.uniform(-1.0, 1.0, (n_env, n, 2))
    speed = rng.uniform(0.5, 1.0, (n_env, n))
    return pos, vel, pref, speed


def pyrvo_velocities(pos, vel, pref, speed, radius):
    out = np.empty_like(pos)
    for e in range(pos.shape[0]):
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(DT)
        for i in range(pos.shape[1]):
            sim.add_agent(tuple(pos[e, i]), NEIGHBOR_DIST, MAX_NEIGHBORS, HORIZON, HORIZON,
                          radius, float(speed[e, i]), tuple(vel[e, i]))
            sim.set_agent_pref_velocity(i, tuple(pref[e, i]))
        sim.do_step()
        for i in range(pos.shape[1]):
            out[e, i] = sim.get_agent_velocity(i).to_tuple()
    return out


def sinrl_velocities(pos, vel, pref, speed, radius, first=0, proxemic=0.0, polygons=(),
                     last=None):
    n_env, n = pos.shape[:2]
    out = vel.copy()
    walls = packed_obstacles(polygons, n_env) if polygons else no_obstacles(n_env)
    orca_velocities(pos, vel, np.full((n_env, n), radius), np.full((n_env, n), proxemic),
                    np.full((n_env, n), 0.5), pref, speed, first, n if last is None else last,
                    NEIGHBOR_DIST, MAX_NEIGHBORS, HORIZON, DT, out, *walls)
    return out


#: a column (counter-clockwise square), a thin wall (segment) and a triangle, placed so that
#: no edge's line crosses another obstacle (RVO2's kd-tree then splits nothing, and its
#: vertex records are exactly :func:`~sinrl.sim.obstacles.pack`'s)
OBSTACLE_SCENE = (
    np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]),
    np.array([[-1.0, 3.2], [3.0, 3.6]]),
    np.array([[2.2, -2.9], [3.2, -2.7], [2.7, -1.9]]),
)
#: an L-shaped (non-convex) block: its reflex edges' lines cut itself, so RVO2 splits it
L_BLOCK = np.array([[-3.4, -3.4], [-1.6, -3.4], [-1.6, -2.8], [-2.8, -2.8], [-2.8, -1.6],
                    [-3.4, -1.6]])


def rvo2_records(polygons, n_env):
    """The obstacle arguments built from RVO2's own processed vertices (split ones included:
    convex, the direction of the edge they split)."""
    sim = pyrvo.RVOSimulator()
    for poly in polygons:
        sim.add_obstacle([tuple(v) for v in poly])
    sim.process_obstacles()
    v = sim.get_num_obstacle_vertices()
    vertex = np.array([sim.get_obstacle_vertex(i).to_tuple() for i in range(v)])
    nxt = np.array([sim.get_next_obstacle_vertex(i) for i in range(v)])
    prv = np.array([sim.get_prev_obstacle_vertex(i) for i in range(v)])
    edge = vertex[nxt] - vertex
    direction = edge / np.linalg.norm(edge, axis=1)[:, None]
    a, b, c = vertex[prv], vertex, vertex[nxt]
    left = (a[:, 0] - c[:, 0]) * (b[:, 1] - a[:, 1]) - (a[:, 1] - c[:, 1]) * (b[:, 0] - a[:, 0])
    convex = (left >= -1e-5) | (prv == nxt)
    return (*(np.repeat(x[None], n_env, axis=0) for x in (vertex, nxt, prv, convex,
                                                          direction)), HORIZON)


def scenes_beside_obstacles(rng, n_env, n, min_clear, polygons=OBSTACLE_SCENE):
    """Agents placed at least ``min_clear`` from every obstacle boundary (outside them)."""
    pos, vel, pref, speed = random_scenes(rng, n_env, n, min_gap=0.65)
    for e in range(n_env):
        for i in range(n):
            while clearance(pos[e, i], polygons) < min_clear or np.any(
                    np.linalg.norm(np.delete(pos[e], i, axis=0) - pos[e, i], axis=1) < 0.65):
                pos[e, i] = rng.uniform(-3.8, 3.8, 2)
    return pos, vel, pref, speed


def pyrvo_obstacle_run(pos, vel, pref, speed, polygons):
    """RVO2's new velocities ``(E, N, 2)`` and each agent's obstacle neighbours (edge start
    vertices in RVO2's order)."""
    out, order = np.empty_like(pos), []
    for e in range(pos.shape[0]):
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(DT)
        for poly in polygons:
            sim.add_obstacle([tuple(v) for v in poly])
        sim.process_obstacles()
        for i in range(pos.shape[1]):
            sim.add_agent(tuple(pos[e, i]), NEIGHBOR_DIST, MAX_NEIGHBORS, HORIZON, HORIZON,
                          0.3, float(speed[e, i]), tuple(vel[e, i]))
            sim.set_agent_pref_velocity(i, tuple(pref[e, i]))
        sim.do_step()
        out[e] = [sim.get_agent_velocity(i).to_tuple() for i in range(pos.shape[1])]
        order.append([[sim.get_agent_obstacle_neighbor(i, k) for k in
                       range(sim.get_agent_num_obstacle_neighbors(i))]
                      for i in range(pos.shape[1])])
    return out, order


def velocities_in_order(pos, vel, pref, speed, records, order):
    """Our velocities with each agent's obstacle neighbours taken in ``order``."""
    vertex, nxt, prv, convex, direction, horizon_obst = records
    out = np.empty_like(pos)
    n = pos.shape[1]
    cap = MAX_NEIGHBORS + vertex.shape[1]
    for e in range(pos.shape[0]):
        for i in range(n):
            ob_v = np.array(order[e][i] + [0] * vertex.shape[1], np.int64)
            out[e, i] = agent_velocity(
                pos[e], vel[e], np.full(n, 0.3), np.zeros(n), np.full(n, 0.5), pref[e],
                speed[e, i], i, NEIGHBOR_DIST, HORIZON, DT, vertex[e], nxt[e], prv[e],
                convex[e], direction[e], horizon_obst, ob_v, len(order[e][i]),
                np.empty(MAX_NEIGHBORS), np.empty(MAX_NEIGHBORS, np.int64), np.empty((4, cap)),
                np.empty((4, cap)))
    return out


def our_neighbors(pos, speed, records):
    """Our obstacle neighbours and their squared distances, per agent."""
    vertex, nxt = records[0], records[1]
    result = []
    for e in range(pos.shape[0]):
        rows = []
        for i in range(pos.shape[1]):
            d, v = np.empty(vertex.shape[1]), np.empty(vertex.shape[1], np.int64)
            reach = (HORIZON * speed[e, i] + 0.3) ** 2
            k = _obstacle_neighbors(vertex[e], nxt[e], pos[e, i, 0], pos[e, i, 1], reach, d, v)
            rows.append((v[:k].tolist(), d[:k]))
        result.append(rows)
    return result


def check_against_pyrvo(pos, vel, pref, speed, polygons, records, atol):
    """RVO2 and we select the same obstacle edges, nearest first; with RVO2's order of
    equally distant edges (its kd-tree's) every velocity agrees, and the batched kernel
    agrees wherever no two edges are equally distant."""
    ref, order = pyrvo_obstacle_run(pos, vel, pref, speed, polygons)
    ours = our_neighbors(pos, speed, records)
    tied = np.zeros(pos.shape[:2], bool)
    for e, rows in enumerate(ours):
        for i, (edges, dist) in enumerate(rows):
            assert sorted(edges) == sorted(order[e][i])
            tied[e, i] = np.any(np.isclose(np.diff(dist), 0.0, atol=1e-9))
            if not tied[e, i]:
                assert edges == order[e][i]
    np.testing.assert_allclose(velocities_in_order(pos, vel, pref, speed, records, order),
                               ref, atol=atol)
    batched = vel.copy()
    n_env, n = pos.shape[:2]
    orca_velocities(pos, vel, np.full((n_env, n), 0.3), np.zeros((n_env, n)),
                    np.full((n_env, n), 0.5), pref, speed, 0, n, NEIGHBOR_DIST, MAX_NEIGHBORS,
                    HORIZON, DT, batched, *records)
    np.testing.assert_allclose(batched[~tied], ref[~tied], atol=atol)
    # the order of equally distant edges rarely changes the velocity
    assert np.mean(np.all(np.abs(batched - ref) <= atol, axis=-1)) > 0.97
    return tied


@pytest.mark.parametrize("n", [1, 4, 10])
def test_matches_pyrvo_with_obstacles(n):
    rng = np.random.default_rng(100 + n)
    pos, vel, pref, speed = scenes_beside_obstacles(rng, 80, n, min_clear=0.35)
    vel *= 2.0  # faster than v_pref too: the cut-off circles and legs of every case
    assert pyrvo_vertices(OBSTACLE_SCENE) == 9  # unsplit: RVO2's records are pack's
    records = packed_obstacles(OBSTACLE_SCENE, len(pos))
    tied = check_against_pyrvo(pos, vel, pref, speed, OBSTACLE_SCENE, records, 1e-4)
    assert 0.0 < tied.mean() < 1.0  # both kinds of agents were compared


def test_matches_pyrvo_when_agents_touch_obstacles():
    # agents closer to an obstacle than their radius: RVO2's collision lines through 0,
    # whose float32 rounding a looser tolerance allows
    rng = np.random.default_rng(5)
    pos, vel, pref, speed = scenes_beside_obstacles(rng, 80, 3, min_clear=0.05)
    records = packed_obstacles(OBSTACLE_SCENE, len(pos))
    check_against_pyrvo(pos, vel, pref, speed, OBSTACLE_SCENE, records, 5e-3)


def test_matches_pyrvo_beside_a_non_convex_obstacle():
    rng = np.random.default_rng(11)
    polygons = (*OBSTACLE_SCENE, L_BLOCK)
    pos, vel, pref, speed = scenes_beside_obstacles(rng, 80, 4, 0.35, polygons)
    vel *= 2.0
    assert pyrvo_vertices(polygons) > 15  # RVO2 splits the L: compare on its own records
    check_against_pyrvo(pos, vel, pref, speed, polygons, rvo2_records(polygons, len(pos)),
                        1e-4)


def pyrvo_vertices(polygons):
    sim = pyrvo.RVOSimulator()
    for poly in polygons:
        sim.add_obstacle([tuple(v) for v in poly])
    sim.process_obstacles()
    return sim.get_num_obstacle_vertices()


def test_obstacles_change_the_velocities():
    # the oracle test would pass with obstacles ignored if no agent met one: it must not
    rng = np.random.default_rng(3)
    pos, vel, pref, speed = scenes_beside_obstacles(rng, 80, 4, min_clear=0.35)
    walled = sinrl_velocities(pos, vel, pref, speed, 0.3, polygons=OBSTACLE_SCENE)
    open_floor = sinrl_velocities(pos, vel, pref, speed, 0.3)
    assert np.mean(np.any(np.abs(walled - open_floor) > 1e-3, axis=-1)) > 0.3


@pytest.mark.parametrize("n", [2, 5, 10, 14])
def test_matches_pyrvo_on_random_scenes(n):
    rng = np.random.default_rng(n)
    pos, vel, pref, speed = random_scenes(rng, 60, n, min_gap=0.65)
    ours = sinrl_velocities(pos, vel, pref, speed, 0.3)
    ref = pyrvo_velocities(pos, vel, pref, speed, 0.3)
    np.testing.assert_allclose(ours, ref, atol=1e-4)


def test_matches_pyrvo_when_agents_overlap():
    # overlapping agents use the 1/dt collision branch, which amplifies RVO2's float32
    # rounding; a looser tolerance still catches any wrong branch.
    rng = np.random.default_rng(7)
    pos, vel, pref, speed = random_scenes(rng, 60, 8, min_gap=0.0)
    ours = sinrl_velocities(pos, vel, pref, speed, 0.3)
    ref = pyrvo_velocities(pos, vel, pref, speed, 0.3)
    assert np.mean(np.abs(ours - ref) < 1e-4) > 0.98
    np.testing.assert_allclose(ours, ref, atol=5e-3)


def test_only_agents_first_to_last_are_moved():
    rng = np.random.default_rng(1)
    pos, vel, pref, speed = random_scenes(rng, 4, 6, min_gap=0.65)
    full = sinrl_velocities(pos, vel, pref, speed, 0.3, first=0)
    humans = sinrl_velocities(pos, vel, pref, speed, 0.3, first=1)
    np.testing.assert_array_equal(humans[:, 0], vel[:, 0])
    np.testing.assert_allclose(humans[:, 1:], full[:, 1:])
    robot = sinrl_velocities(pos, vel, pref, speed, 0.3, first=0, last=1)  # the planner's call
    np.testing.assert_array_equal(robot[:, 1:], vel[:, 1:])
    np.testing.assert_array_equal(robot[:, 0], full[:, 0])
    assert not np.allclose(full[:, 0], vel[:, 0])


def test_never_faster_than_max_speed():
    rng = np.random.default_rng(2)
    pos, vel, pref, speed = random_scenes(rng, 100, 10, min_gap=0.0)
    ours = sinrl_velocities(pos, vel, pref * 3, speed, 0.3, proxemic=0.5)
    assert np.all(np.linalg.norm(ours, axis=-1) <= speed + 1e-9)


def test_humans_never_exceed_v_pref_in_episodes():
    sim = CrowdSim(SimConfig(scenario="circle_crossing"), 32)
    sim.seed(list(range(32)))
    sim.reset()
    rng = np.random.default_rng(0)
    for _ in range(60):
        sim.step(np.stack([rng.uniform(0, 1, 32), rng.uniform(-0.7, 0.7, 32)], axis=1))
        speed = np.linalg.norm(sim.state.vel[:, 1:], axis=-1)
        assert np.all(speed <= sim.state.v_pref[:, 1:] + 1e-9)


def test_proxemic_radius_keeps_humans_farther_from_a_standing_robot():
    def closest_pass(proxemic):
        # a human walks straight at a standing robot; report its smallest centre distance
        pos = np.array([[[0.0, 0.0], [-4.0, 0.01]]])
        vel = np.zeros((1, 2, 2))
        goal = np.array([[4.0, 0.0]])
        best = np.inf
        for _ in range(40):
            d = goal - pos[0, 1]
            pref = np.zeros((1, 2, 2))
            pref[0, 1] = d / np.linalg.norm(d)
            out = vel.copy()
            orca_velocities(pos, vel, np.full((1, 2), 0.3), np.array([[0.0, proxemic]]),
                            np.full((1, 2), 0.5), pref, np.ones((1, 2)), 1, 2, NEIGHBOR_DIST,
                            MAX_NEIGHBORS, HORIZON, DT, out, *no_obstacles(1))
            vel = out
            pos = pos + vel * DT
            best = min(best, np.linalg.norm(pos[0, 1] - pos[0, 0]))
        return best

    plain, social = closest_pass(0.0), closest_pass(0.6)
    assert plain >= 0.6 - 1e-6
    assert social >= 0.6 + 0.6 - 0.05
    assert social > plain + 0.4
