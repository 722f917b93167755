import math

import numpy as np
import pytest
import torch

from sinrl.envs import RewardConfig, make_vec_env
from sinrl.policies.sarl import (
    ALONE_DISTANCE,
    SarlConfig,
    SarlPolicy,
    ValueNetwork,
    action_set,
    joint_state,
    one_step_lookahead,
    state_joint,
    steps_to_goal,
)
from sinrl.sim import CrowdState, SimConfig

CONFIG = SimConfig(scenario="circle_crossing", n_agents=3)
NO_REWARD = RewardConfig(goal=0, collision=0, timeout=0, progress=0, retreat=0, velocity=0,
                         proxemic=0)


def open_field() -> CrowdState:
    """Robot at the origin facing +x, goal 5 m ahead; two humans far away."""
    s = CrowdState.zeros(1, 3)
    s.pos[0] = [[0.0, 0.0], [-8.0, 8.0], [-8.0, -8.0]]
    s.goal[0, 0] = [5.0, 0.0]
    s.radius[:] = 0.3
    return s


class MinusGoalDistance(torch.nn.Module):
    """A hand-made value function: V(s) = -d_g (joint feature 0)."""

    config = SarlConfig()

    def forward(self, joint):
        return -joint[:, 0, 0]


class PreferLeft(MinusGoalDistance):
    """V(s) = robot heading in the goal frame (minus 10, below the reward's bound on any
    return): turning left is best."""

    def forward(self, joint):
        return joint[:, 0, 2] - 10.0


def test_action_set_layout():
    a = action_set(5, 17)
    assert a.shape == (102, 2)
    np.testing.assert_array_equal(a[8], [-1.0, 0.0])  # standing still
    assert np.all(a[:17, 0] == -1.0)  # turning in place
    speeds = np.unique((a[17:, 0] + 1) / 2)
    assert len(speeds) == 5 and speeds.max() == pytest.approx(1.0) and speeds.min() > 0
    assert np.all(np.diff(speeds) > 0) and np.all(np.diff(np.diff(speeds)) > 0)  # exponential
    turns = np.unique(a[:, 1])
    assert len(turns) == 17 and turns[0] == -1.0 and turns[-1] == 1.0 and 0.0 in turns


def test_joint_state_hand_case():
    # robot at the origin, goal straight up (+y): the goal frame is rotated by pi/2
    pos = np.array([[[0.0, 0.0], [0.0, 2.0]]])
    vel = np.array([[[0.0, 1.0], [1.0, 0.0]]])
    j = joint_state(pos, vel, np.array([math.pi / 2]), np.array([[0.0, 5.0]]), np.array([0.8]),
                    np.array([[0.3, 0.4]]))
    assert j.shape == (1, 1, 13)
    np.testing.assert_allclose(j[0, 0], [5.0, 0.8, 0.0, 0.3, 1.0, 0.0,  # robot, goal frame
                                         2.0, 0.0, 0.0, -1.0, 0.4, 2.0, 0.7], atol=1e-6)


def test_lookahead_chooses_the_best_action_of_a_hand_made_value_function():
    state = open_field()
    straight = SarlPolicy(MinusGoalDistance(), NO_REWARD).predict_state(state, CONFIG)
    np.testing.assert_allclose(straight, [[1.0, 0.0]])  # full speed straight at the goal
    left = SarlPolicy(PreferLeft(), NO_REWARD).predict_state(state, CONFIG)
    assert left[0, 1] == 1.0  # the largest left turn


def test_q_values_are_reward_plus_discounted_value():
    state = open_field()
    policy = SarlPolicy(MinusGoalDistance(), RewardConfig())
    q = policy.q_values(state, CONFIG)
    zero_reward = SarlPolicy(MinusGoalDistance(), NO_REWARD).q_values(state, CONFIG)
    step = (policy.actions[:, 0] + 1) / 2 * CONFIG.dt  # v_pref 1
    turn = math.pi / 4 * policy.actions[:, 1]
    after = np.hypot(5.0 - step * np.cos(turn), step * np.sin(turn))
    assert q.shape == (1, 102)
    # the reward is the progress term alone here (no human within r_SI, no event)
    np.testing.assert_allclose(q[0] - zero_reward[0], RewardConfig().progress * (5.0 - after),
                               atol=1e-6)
    # Q = 0 + gamma V(s') with V = -d_g
    np.testing.assert_allclose(zero_reward[0], -after * 0.99, atol=1e-5)


class Optimistic(MinusGoalDistance):
    """V(s) = 10 everywhere: more than any return the reward allows."""

    def forward(self, joint):
        return torch.full((len(joint),), 10.0)


def test_an_overestimated_value_cannot_keep_the_robot_beside_its_goal():
    state = open_field()
    state.pos[0, 0] = [4.68, 0.0]  # 0.32 m before the goal, facing it
    policy = SarlPolicy(Optimistic(), RewardConfig())
    q = policy.q_values(state, CONFIG)
    stand = int(np.flatnonzero((policy.actions == [-1.0, 0.0]).all(1))[0])
    # V is clipped to the goal bonus plus progress over the remaining distance
    assert q[0, stand] == pytest.approx(0.99 * (4.0 + 0.1 * 0.32))
    action = policy.predict_state(state, CONFIG)
    after = state.pos[0, 0, 0] + (action[0, 0] + 1) / 2 * CONFIG.dt
    assert after >= 5.0 - CONFIG.goal_tolerance  # it enters the goal zone


class OptimisticDiscounted(Optimistic):
    config = SarlConfig(ceiling="discounted")


def test_a_discounted_ceiling_breaks_the_tie_of_turning_and_standing_toward_the_goal():
    # an overestimating V clipped to the undiscounted ceiling depends on the distance alone:
    # every turn in place ties with standing still, and the tie-break decides (docs/training.md)
    state = open_field()
    state.heading[0] = -7 * math.pi / 8  # the goal 157.5° to the robot's left
    plain = SarlPolicy(Optimistic(), RewardConfig())
    stand = int(np.flatnonzero((plain.actions == [-1.0, 0.0]).all(1))[0])
    left = int(np.flatnonzero((plain.actions == [-1.0, 1.0]).all(1))[0])
    q = plain.q_values(state, CONFIG)
    assert q[0, left] == q[0, stand]
    discounted = SarlPolicy(OptimisticDiscounted(), RewardConfig())
    q = discounted.q_values(state, CONFIG)
    assert q[0, left] > q[0, stand]
    assert discounted.predict_state(state, CONFIG)[0, 1] > 0.0  # it turns toward the goal


def test_an_overestimating_robot_turned_away_reaches_its_goal_under_the_discounted_ceiling():
    sim = SimConfig.from_dict({**SimConfig(scenario="circle_crossing", n_agents=1).to_dict(),
                               "variation": {"share": 1.0, "heading": [math.pi, math.pi]}})
    env = make_vec_env("circle_crossing", 1, seed=3, sim_config=sim)
    policy = SarlPolicy(OptimisticDiscounted(), RewardConfig())
    env.reset()
    for _ in range(sim.time_limit):
        _, _, done, info = env.step(policy.predict_state(env.core.sim.state, sim))
        if done[0]:
            break
    assert info[0]["event"] == "goal"


def test_steps_to_goal_is_the_straight_drive_and_a_lower_bound_turned_away():
    d = torch.tensor([0.2, 1.0, 5.0, 5.0])
    v = torch.tensor([1.0, 0.5, 1.0, 1.0])
    offset = torch.tensor([0.0, 0.0, 0.0, -math.pi])
    steps = steps_to_goal(d, v, offset, CONFIG)
    # facing the goal: full speed straight ahead, counted step by step
    for i in range(3):
        n = 1
        while d[i] - n * v[i] * CONFIG.dt > CONFIG.goal_tolerance:
            n += 1
        assert steps[i] == n
    # turned away: 2 steps can make no progress (heading >= 90° off after a 45° turn), and
    # turning in place first (4 steps) then driving is one way that takes longer
    assert steps[3] == steps[2] + 2
    assert steps[3] <= steps[2] + round(math.pi / CONFIG.max_dtheta)


def test_the_discounted_ceiling_is_below_the_undiscounted_one():
    torch.manual_seed(0)
    joint = torch.rand(64, 3, 13) * 8.0
    joint[:, :, 1] = 0.5 + 0.5 * torch.rand(64, 1)
    values = torch.full((64,), 100.0)
    plain = SarlPolicy(Optimistic(), RewardConfig()).bounded(values, joint)
    discounted = SarlPolicy(OptimisticDiscounted(), RewardConfig()).bounded(values, joint,
                                                                            CONFIG)
    assert (discounted <= plain).all() and (discounted < plain).any()
    with pytest.raises(ValueError, match="sim_config"):
        SarlPolicy(OptimisticDiscounted(), RewardConfig()).bounded(values, joint)


def test_lookahead_sees_a_collision_as_terminal():
    state = open_field()
    state.pos[0, 1] = [0.5, 0.0]  # a human right in front
    policy = SarlPolicy(MinusGoalDistance(), RewardConfig())
    q = policy.q_values(state, CONFIG)
    fast_straight = int(np.flatnonzero((policy.actions == [1.0, 0.0]).all(1))[0])
    r = RewardConfig()
    # collision, no bootstrap; the human is within r_SI (velocity term) and, with the assumed
    # 0.5 m proxemic radius, intruded on
    assert q[0, fast_straight] == pytest.approx(-r.collision - r.velocity * 1.0 - r.proxemic)
    assert policy.predict_state(state, CONFIG)[0, 0] < 1.0


def test_attention_split_equals_the_concatenated_input():
    torch.manual_seed(0)
    net = ValueNetwork()
    joint = torch.randn(4, 6, 13)
    embed = net.mlp1(joint)
    scores = net.attention(torch.cat([embed, embed.mean(1, keepdim=True).expand_as(embed)], 2))
    torch.testing.assert_close(net.attention_weights(joint), torch.softmax(scores[..., 0], 1))


def test_value_network_is_permutation_invariant_and_batches_envs():
    torch.manual_seed(0)
    net = ValueNetwork()
    env = make_vec_env("random", 4, seed=3)
    env.reset()
    joint = torch.from_numpy(state_joint(env.core.sim.state))
    assert joint.shape == (4, 9, 13)
    perm = torch.randperm(9)
    torch.testing.assert_close(net(joint), net(joint[:, perm]))
    torch.testing.assert_close(net(joint)[2:3], net(joint[2:3]))


def test_absent_humans_are_standing_stand_ins_behind_the_robot():
    state = open_field()  # goal 5 m along +x
    state.heading[0] = 0.5  # the stand-in does not follow the heading
    state.vel[0] = [[0.5, 0.0], [1.0, 0.0], [0.0, 1.0]]
    state.present[0, 2] = False
    state.pos[0, 2] = [1e4, 1e4]  # parked, as a training distribution's variation does
    expected = open_field()
    expected.heading[0], expected.vel[0] = 0.5, state.vel[0]
    expected.pos[0, 2], expected.vel[0, 2] = [-ALONE_DISTANCE, 0.0], 0.0
    np.testing.assert_allclose(state_joint(state), state_joint(expected), atol=1e-5)
    assert np.abs(state_joint(state)).max() <= ALONE_DISTANCE + 1  # no parking distances


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi])
def test_a_robot_alone_sees_the_same_stand_in_after_every_action(heading):
    alone = CrowdState.zeros(1, 1)
    alone.goal[0, 0], alone.radius[:], alone.heading[0] = [5.0, 0.0], 0.3, heading
    pred, _, _ = one_step_lookahead(alone, action_set(), CONFIG, RewardConfig(), 0.5)
    human = state_joint(pred)[:, 0, 6:]  # (A, 7): the stand-in in the goal-aligned frame
    np.testing.assert_allclose(human, np.broadcast_to(human[0], human.shape), atol=1e-4)
    assert human[0, 0] == pytest.approx(-ALONE_DISTANCE)  # behind, never towards the goal
    assert human[0, 1] == pytest.approx(0.0, abs=1e-4)


def test_a_crowd_all_absent_is_valued_as_a_robot_alone():
    torch.manual_seed(0)
    policy = SarlPolicy(ValueNetwork())
    crowd = open_field()
    crowd.present[0, 1:] = False
    alone = CrowdState.zeros(1, 1)
    alone.goal[0, 0], alone.radius[:] = [5.0, 0.0], 0.3
    for s in (crowd, alone):
        s.heading[0] = 2.0
    np.testing.assert_allclose(policy.values(state_joint(crowd)),
                               policy.values(state_joint(alone)), rtol=1e-5)
    np.testing.assert_allclose(policy.q_values(crowd, CONFIG),
                               policy.q_values(alone, CONFIG), rtol=1e-5, atol=1e-6)


def test_bad_config():
    with pytest.raises(ValueError, match="sarl.gamma"):
        SarlConfig(gamma=1.5)
    with pytest.raises(ValueError, match="sarl.mlp1"):
        SarlConfig(mlp1=())
    with pytest.raises(ValueError, match="sarl.ceiling.*undiscounted, discounted"):
        SarlConfig(ceiling="tight")
