import numpy as np
import pytest

from sinrl.envs import CrowdNavEnv, ObservationConfig
from sinrl.policies import GoalSeekingPolicy


def test_turns_toward_the_goal_at_full_speed():
    env = CrowdNavEnv("circle_crossing", n_agents=2,
                      obs_config=ObservationConfig(frame="world"))
    obs, info = env.reset(seed=1)
    action, _ = GoalSeekingPolicy(frame="world").predict(obs)
    assert action.shape == (1, 2) and action[0, 0] == 1.0
    # the robot starts facing its goal: no turn needed
    assert abs(action[0, 1]) < 1e-5
    obs[3] += 0.1  # world frame: heading 0.1 rad to the left of the goal -> turn right
    action, _ = GoalSeekingPolicy(frame="world").predict(obs)
    assert action[0, 1] == pytest.approx(-0.1 / (np.pi / 4), abs=1e-5)


def test_robot_frame_needs_no_heading():
    env = CrowdNavEnv("random", n_agents=2)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(np.array([1.0, 1.0]))  # turn away from the goal
    action, _ = GoalSeekingPolicy().predict(obs)
    assert action[0, 1] < -0.9  # turn back (right)
