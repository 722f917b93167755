import numpy as np
import pytest

from sinrl.envs import CrowdNavEnv
from sinrl.policies import GoalSeekingPolicy


def test_turns_toward_the_goal_at_full_speed():
    env = CrowdNavEnv("circle_crossing", n_agents=2)
    obs, info = env.reset(seed=1)
    action, _ = GoalSeekingPolicy().predict(obs)
    assert action.shape == (1, 2) and action[0, 0] == 1.0
    # the robot starts facing its goal: no turn needed
    assert abs(action[0, 1]) < 1e-5
    obs[3] += 0.1  # heading 0.1 rad to the left of the goal: turn right
    action, _ = GoalSeekingPolicy().predict(obs)
    assert action[0, 1] == pytest.approx(-0.1 / (np.pi / 4), abs=1e-5)
