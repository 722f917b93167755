"""Batched ORCA against RVO2 (pyrvo) as the oracle."""

import numpy as np
import pytest

from sinrl.sim import CrowdSim, SimConfig
from sinrl.sim.orca import orca_velocities

pyrvo = pytest.importorskip("pyrvo")

DT, NEIGHBOR_DIST, MAX_NEIGHBORS, HORIZON = 0.25, 10.0, 10, 5.0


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


def sinrl_velocities(pos, vel, pref, speed, radius, first=0, proxemic=0.0):
    n_env, n = pos.shape[:2]
    out = vel.copy()
    orca_velocities(pos, vel, np.full((n_env, n), radius), np.full((n_env, n), proxemic),
                    np.full((n_env, n), 0.5), pref, speed, first, NEIGHBOR_DIST, MAX_NEIGHBORS,
                    HORIZON, DT, out)
    return out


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


def test_agents_before_first_are_not_moved():
    rng = np.random.default_rng(1)
    pos, vel, pref, speed = random_scenes(rng, 4, 6, min_gap=0.65)
    ours = sinrl_velocities(pos, vel, pref, speed, 0.3, first=1)
    np.testing.assert_array_equal(ours[:, 0], vel[:, 0])
    full = sinrl_velocities(pos, vel, pref, speed, 0.3, first=0)
    np.testing.assert_allclose(ours[:, 1:], full[:, 1:])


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
                            np.full((1, 2), 0.5), pref, np.ones((1, 2)), 1, NEIGHBOR_DIST,
                            MAX_NEIGHBORS, HORIZON, DT, out)
            vel = out
            pos = pos + vel * DT
            best = min(best, np.linalg.norm(pos[0, 1] - pos[0, 0]))
        return best

    plain, social = closest_pass(0.0), closest_pass(0.6)
    assert plain >= 0.6 - 1e-6
    assert social >= 0.6 + 0.6 - 0.05
    assert social > plain + 0.4
