import math

import numpy as np
import pytest

from sinrl.envs.core import to_command
from sinrl.policies.model_based import ModelBasedPolicy
from sinrl.sim import COLLISION, GOAL, RUNNING, CrowdState, SimConfig, step
from sinrl.sim.planner import unicycle_action

CONFIG = SimConfig(scenario="circle_crossing", n_agents=2)


def head_on() -> CrowdState:
    """Robot at (0, -4) facing +y toward (0, 4); a human at (0, 4) walking to (0, -4)."""
    s = CrowdState.zeros(1, 2)
    s.pos[0] = [[0.0, -4.0], [0.0, 4.0]]
    s.goal[0] = [[0.0, 4.0], [0.0, -4.0]]
    s.vel[0, 1] = [0.0, -1.0]
    s.radius[:] = 0.3
    s.proxemic[0, 1] = 0.5
    s.heading[:] = math.pi / 2
    s.start_dist[:] = 8.0
    return s


def run(policy, state, steps=120):
    """Drive one episode with the pure step function; returns (event, smallest gap)."""
    gap = np.inf
    for _ in range(steps):
        if hasattr(policy, "predict_state"):
            action = policy.predict_state(state, CONFIG)
        else:  # the straight-line baseline: turn toward the goal, full speed
            action = np.array([[1.0, 0.0]], np.float32)
        state, events = step(state, to_command(action, state.v_pref[:, 0], CONFIG.max_dtheta),
                             CONFIG)
        gap = min(gap, float(state.min_gap[0]))
        if events[0] != RUNNING:
            return int(events[0]), gap
    return RUNNING, gap


@pytest.mark.parametrize("model", ["orca", "sfm"])
def test_robot_avoids_a_head_on_human_and_reaches_its_goal(model):
    event, gap = run(ModelBasedPolicy(model), head_on())
    assert event == GOAL
    assert gap > 0.05


def test_a_human_that_does_not_yield_is_hit_by_a_straight_drive_but_not_by_orca():
    # a human much faster than the robot's dodge leaves it to the robot: the human model
    # has max speed v_pref, so freeze it (v_pref ~ 0) in place on the robot's path
    s = head_on()
    s.goal[0, 1] = s.pos[0, 1] = [0.0, 0.0]
    s.vel[0, 1] = 0.0
    s.v_pref[0, 1] = 1e-6
    assert run(None, s.copy())[0] == COLLISION
    assert run(ModelBasedPolicy("orca"), s.copy())[0] == GOAL


def test_unicycle_action_follows_the_velocity():
    heading = np.array([0.0, 0.0, 0.0])
    vel = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    a = unicycle_action(vel, heading, np.ones(3), math.pi / 4)
    np.testing.assert_allclose(a[0], [1.0, 0.0], atol=1e-6)  # straight on at full speed
    assert a[1, 1] == pytest.approx(1.0) and a[1, 0] == pytest.approx(2 * math.cos(math.pi / 4) - 1)
    assert a[2, 0] == pytest.approx(-1.0)  # never backwards: stop and turn
    assert abs(a[2, 1]) == pytest.approx(1.0)


def test_unknown_model_and_negative_margin():
    with pytest.raises(ValueError, match="orca"):
        ModelBasedPolicy("rvo")
    with pytest.raises(ValueError, match="safety_space"):
        ModelBasedPolicy("orca", safety_space=-0.1)


def test_planners_do_not_read_the_humans_awareness():
    from sinrl.envs import make_vec_env
    from sinrl.policies import SarlPolicy, ValueNetwork

    env = make_vec_env("circle_crossing", 8, seed=4)
    env.reset()
    state = env.core.sim.state
    other = state.copy()
    other.awareness[:, 1:] = np.where(state.awareness[:, 1:] > 0, 0.0, 0.5)
    config = env.core.sim_config
    for policy in (ModelBasedPolicy("orca"), ModelBasedPolicy("sfm"),
                   SarlPolicy(ValueNetwork())):
        np.testing.assert_array_equal(policy.predict_state(state, config),
                                      policy.predict_state(other, config))
