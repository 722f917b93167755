import numpy as np

from sinrl.sim import CrowdSim, SimConfig
from sinrl.sim.obstacles import pack
from sinrl.sim.sfm import sfm_velocities

#: the obstacle arguments of a wall-free scene
NO_WALLS = (np.zeros((1, 0, 2)), np.zeros((1, 0), np.int64), np.zeros((1, 0), np.int64), 0,
            10.0, 0.2)


def test_free_human_relaxes_to_preferred_velocity():
    pos = np.array([[[0.0, 0.0], [20.0, 20.0]]])
    vel = np.zeros((1, 2, 2))
    pref = np.array([[[0.0, 0.0], [0.8, 0.0]]])
    out = vel.copy()
    sfm_velocities(pos, vel, np.full((1, 2), 0.3), np.zeros((1, 2)), np.full((1, 2), 0.5), pref,
                   np.ones((1, 2)), 1, 2, 0.5, 4.0, 0.3, 0.35, 10.0, 0.25, out, *NO_WALLS)
    # beyond neighbor_dist there is no repulsion: v = 0 + (0.8 - 0) / 0.5 * 0.25 = 0.4
    np.testing.assert_allclose(out[0, 1], [0.4, 0.0])


def test_repulsion_points_away_and_grows_with_proxemic_radius():
    pos = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    vel = np.zeros((1, 2, 2))
    pref = np.zeros((1, 2, 2))

    def push(proxemic):
        out = vel.copy()
        sfm_velocities(pos, vel, np.full((1, 2), 0.3), np.array([[0.0, proxemic]]),
                       np.full((1, 2), 0.5), pref, np.full((1, 2), 5.0), 1, 2, 0.5, 4.0, 0.3, 0.35,
                       10.0, 0.25, out, *NO_WALLS)
        return out[0, 1]

    small, large = push(0.0), push(0.6)
    assert small[0] > 0 and abs(small[1]) < 1e-12
    assert large[0] > small[0]


def test_sfm_humans_never_exceed_v_pref():
    sim = CrowdSim(SimConfig(scenario="circle_interaction", human_model="sfm"), 16)
    sim.seed(list(range(16)))
    sim.reset()
    for _ in range(80):
        sim.step(np.zeros((16, 2)))
        speed = np.linalg.norm(sim.state.vel[:, 1:], axis=-1)
        assert np.all(speed <= sim.state.v_pref[:, 1:] + 1e-9)


def test_a_wall_repels_with_helbings_exponential():
    # a standing human 0.5 m from a thin wall along y = 1: F = A_w exp((r - d) / B_w),
    # pointing away from the wall's nearest point; v = F dt from rest (pref 0)
    one = pack([np.array([[-5.0, 1.0], [5.0, 1.0]])], 2)
    walls = (one.vertex[None], one.next[None], one.polygon[None], 1, 10.0, 0.2)
    pos = np.array([[[9.0, 9.0], [0.0, 0.5]]])
    vel, pref, out = np.zeros((1, 2, 2)), np.zeros((1, 2, 2)), np.zeros((1, 2, 2))
    sfm_velocities(pos, vel, np.full((1, 2), 0.3), np.zeros((1, 2)), np.full((1, 2), 0.5), pref,
                   np.full((1, 2), 5.0), 1, 2, 0.5, 0.0, 0.3, 0.35, 10.0, 0.25, out, *walls)
    expected = 10.0 * np.exp((0.3 - 0.5) / 0.2) * 0.25
    np.testing.assert_allclose(out[0, 1], [0.0, -expected])
