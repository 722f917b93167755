"""Shared test helpers."""

from __future__ import annotations

import numpy as np
import pytest

from sinrl.sim import CrowdState


def make_state(robot, humans, *, goal=(10.0, 0.0), heading=0.0, radius=0.3, proxemic=0.0,
               v_pref=1.0, robot_vel=(0.0, 0.0), human_vel=None, human_goals=None):
    """A one-env state with the robot at ``robot`` and humans at ``humans`` (list of (x, y))."""
    n = 1 + len(humans)
    s = CrowdState.zeros(1, n)
    s.pos[0, 0] = robot
    s.pos[0, 1:] = np.asarray(humans, dtype=float).reshape(-1, 2)
    s.vel[0, 0] = robot_vel
    if human_vel is not None:
        s.vel[0, 1:] = human_vel
    s.goal[0, 0] = goal
    s.goal[0, 1:] = s.pos[0, 1:] if human_goals is None else human_goals
    s.radius[:] = radius
    s.proxemic[0, 1:] = proxemic
    s.v_pref[:] = v_pref
    s.heading[0] = heading
    s.start_dist[0] = np.linalg.norm(s.goal[0, 0] - s.pos[0, 0])
    return s


@pytest.fixture
def state_factory():
    return make_state
