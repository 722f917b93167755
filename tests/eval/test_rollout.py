import numpy as np
import pytest

from sinrl.envs import make_vec_env
from sinrl.eval import collect_episodes
from sinrl.policies import GoalSeekingPolicy
from sinrl.policies.model_based import ModelBasedPolicy


def test_collects_every_episode_with_consistent_trajectories(tmp_path):
    env = make_vec_env("circle_crossing", 3, seed=0)
    ep = collect_episodes(env, GoalSeekingPolicy(), 7)
    assert ep.robot_pos.shape == (7, 201, 2) and ep.human_pos.shape == (7, 201, 7, 2)
    assert set(ep.outcome) <= {"goal", "collision", "timeout"}
    for k in range(7):
        n = ep.length[k]
        assert np.all(np.isfinite(ep.robot_pos[k, : n + 1]))
        assert np.all(np.isnan(ep.robot_pos[k, n + 1:]))
        assert ep.metrics[k]["steps"] == n and ep.metrics[k]["outcome"] == ep.outcome[k]
        # path length of the trajectory equals the env's metric
        path = np.linalg.norm(np.diff(ep.robot_pos[k, : n + 1], axis=0), axis=1).sum()
        assert path == pytest.approx(ep.metrics[k]["path_length"])
        # starts on the circle of the scenario, goal near the antipode
        assert np.linalg.norm(ep.robot_pos[k, 0]) == pytest.approx(4.0)
        assert np.all(np.abs(ep.goal[k] + ep.robot_pos[k, 0]) <= 0.5 + 1e-9)
    ep.save(tmp_path / "episodes.npz")
    loaded = np.load(tmp_path / "episodes.npz")
    np.testing.assert_array_equal(loaded["length"], ep.length)


def test_episodes_do_not_depend_on_batch_size_for_env_zero():
    a = collect_episodes(make_vec_env("random", 1, seed=4), GoalSeekingPolicy(), 2)
    b = collect_episodes(make_vec_env("random", 4, seed=4), GoalSeekingPolicy(), 8)
    # env 0 runs episodes 0 and 4 of the batch; alone it runs 0 and 1
    np.testing.assert_array_equal(a.robot_pos[0], b.robot_pos[0])
    np.testing.assert_array_equal(a.robot_pos[1], b.robot_pos[4])


def test_bad_episode_count():
    with pytest.raises(ValueError, match="n_episodes"):
        collect_episodes(make_vec_env("random", 1, seed=0), GoalSeekingPolicy(), 0)


def test_state_policies_run_in_the_same_harness():
    env = make_vec_env("circle_crossing", 4, seed=2)
    ep = collect_episodes(env, ModelBasedPolicy("orca"), 6)
    assert list(ep.outcome) == ["goal"] * 6
    again = collect_episodes(make_vec_env("circle_crossing", 4, seed=2),
                             ModelBasedPolicy("orca"), 6)
    np.testing.assert_array_equal(ep.robot_pos, again.robot_pos)  # deterministic
