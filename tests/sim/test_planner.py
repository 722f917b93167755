"""The robot's planner helpers (sinrl.sim.planner): the wall shield."""

import numpy as np

from sinrl.sim import CrowdState, SimConfig
from sinrl.sim.obstacles import pack
from sinrl.sim.planner import off_walls

CONFIG = SimConfig(scenario="corridor")


def facing_a_wall(distance: float) -> CrowdState:
    """A robot at the origin heading +x, a thin wall across its path ``distance`` m ahead,
    one human far away."""
    wall = pack([np.array([[distance, -5.0], [distance, 5.0]])], 2)
    state = CrowdState.zeros(1, 2, n_vertices=2, n_polygons=1)
    state.pos[0, 1] = [-8.0, 8.0]
    state.radius[:] = 0.3
    for name, value in (("vertex", wall.vertex), ("next", wall.next), ("prev", wall.prev),
                        ("convex", wall.convex), ("direction", wall.direction),
                        ("polygon", wall.polygon)):
        getattr(state, f"obstacle_{name}")[0] = value
    state.obstacle_used[:] = True
    return state


def test_an_action_into_a_wall_is_slowed_to_the_walls_horizon():
    state = facing_a_wall(1.0)
    kept = off_walls(state, CONFIG, np.array([[1.0, 0.0]], np.float32), safety_space=0.1)
    speed = (kept[0, 0] + 1.0) / 2.0  # v_pref 1
    # ORCA's obstacle line: reach the wall's margin no sooner than the horizon
    room = (1.0 - 0.3 - 0.1) / CONFIG.orca.time_horizon_obst
    assert 0.0 < speed <= room + 1e-6 and abs(kept[0, 1]) < 1e-6


def test_actions_that_keep_off_the_walls_are_left_as_they_are():
    state = facing_a_wall(1.0)
    away = np.array([[-0.7, 1.0]], np.float32)  # slow (0.15 m/s) and turning 45° off it
    np.testing.assert_array_equal(off_walls(state, CONFIG, away), away)
    far = facing_a_wall(9.0)
    ahead = np.array([[1.0, 0.0]], np.float32)
    np.testing.assert_array_equal(off_walls(far, CONFIG, ahead), ahead)
    open_floor = CrowdState.zeros(1, 2)
    np.testing.assert_array_equal(off_walls(open_floor, CONFIG, ahead), ahead)
