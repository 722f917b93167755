"""The Gymnasium env, the batched SB3 VecEnv, their equality and their checkers."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import sinrl
from sinrl.envs import TERMS, CrowdNavEnv, make_vec_env

ROBOT_KEYS = {"position", "velocity", "heading", "goal", "v_pref", "radius"}
HUMAN_KEYS = {"awareness", "position", "velocity", "radius", "proxemic_radius", "goal"}
METRIC_KEYS = {"outcome", "steps", "path_length", "distance_ratio", "proxemic_violations",
               "min_distance", "human_speed_deviation"}


@pytest.mark.parametrize("env_id", list(sinrl.ENV_IDS))
def test_registered_envs_pass_the_checkers(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    gym_check_env(env.unwrapped, skip_render_check=False)
    sb3_check_env(gym.make(env_id), warn=True)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8


def actions(steps, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, (steps, 2)).astype(np.float32)


@pytest.mark.parametrize("scenario", ["circle_crossing", "random"])
def test_vec_env_equals_single_env_step_for_step(scenario):
    n, seed, steps = 3, 11, 250
    vec = make_vec_env(scenario, n, seed=seed)
    obs = vec.reset()
    singles = [CrowdNavEnv(scenario) for _ in range(n)]
    first = [env.reset(seed=seed + e)[0] for e, env in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(first))
    acts = actions(steps)
    done_seen = 0
    for t in range(steps):
        obs, rew, done, infos = vec.step(np.tile(acts[t], (n, 1)))
        for e, env in enumerate(singles):
            o, r, term, trunc, info = env.step(acts[t])
            assert done[e] == (term or trunc)
            assert rew[e] == pytest.approx(r)
            assert infos[e]["event"] == info["event"]
            if done[e]:
                done_seen += 1
                np.testing.assert_array_equal(infos[e]["terminal_observation"], o)
                assert infos[e]["TimeLimit.truncated"] == trunc
                assert infos[e]["episode_metrics"] == info["episode_metrics"]
                o, _ = env.reset()
            np.testing.assert_array_equal(obs[e], o)
    assert done_seen >= n


def test_infos_carry_every_field():
    vec = make_vec_env("random", 2, seed=0)
    vec.reset()
    _, rew, _, infos = vec.step(np.zeros((2, 2), np.float32))
    n_humans = 9
    for e, info in enumerate(infos):
        assert set(info["robot"]) == ROBOT_KEYS
        assert set(info["humans"]) == HUMAN_KEYS
        assert info["humans"]["position"].shape == (n_humans, 2)
        assert info["humans"]["proxemic_radius"].shape == (n_humans,)
        assert set(info["reward_terms"]) == set(TERMS)
        assert sum(info["reward_terms"].values()) == pytest.approx(rew[e], abs=1e-6)
        assert info["event"] == "running"


def test_info_arrays_are_snapshots():
    vec = make_vec_env("circle_crossing", 1, seed=0)
    vec.reset()
    _, _, _, infos = vec.step(np.ones((1, 2), np.float32))
    before = infos[0]["robot"]["position"].copy()
    for _ in range(5):
        vec.step(np.ones((1, 2), np.float32))
    np.testing.assert_array_equal(infos[0]["robot"]["position"], before)


def test_timeout_is_a_truncation_with_metrics():
    vec = make_vec_env("circle_crossing", 2, seed=3)
    vec.reset()
    stay = np.tile([-1.0, 0.0], (2, 1)).astype(np.float32)  # v = 0: never reaches the goal
    for t in range(200):
        _, rew, done, infos = vec.step(stay)
        if t < 199:
            assert not done.any()
    assert done.all()
    for info in infos:
        if info["event"] == "collision":
            continue
        assert info["event"] == "timeout" and info["TimeLimit.truncated"] is True
        assert set(info["episode_metrics"]) >= METRIC_KEYS
        assert info["episode_metrics"]["steps"] == 200
        assert info["episode_metrics"]["path_length"] == 0.0


def test_goal_seeking_robot_reaches_goal_with_terminated_not_truncated():
    env = CrowdNavEnv("circle_crossing", n_agents=2)
    _, info = env.reset(seed=0)
    for _ in range(200):
        to_goal = info["robot"]["goal"] - info["robot"]["position"]
        turn = np.arctan2(to_goal[1], to_goal[0]) - info["robot"]["heading"]
        turn = (turn + np.pi) % (2 * np.pi) - np.pi
        _, reward, term, trunc, info = env.step(np.array([1.0, np.clip(turn / (np.pi / 4), -1, 1)]))
        if term or trunc:
            break
    assert term and not trunc and info["event"] == "goal"
    m = info["episode_metrics"]
    assert m["outcome"] == "goal" and 0.9 < m["distance_ratio"] < 1.2


def test_vec_env_seeding_reproduces():
    def rollout():
        vec = make_vec_env("random", 4, seed=5)
        out = [vec.reset()]
        for a in actions(50):
            out.append(vec.step(np.tile(a, (4, 1)))[0])
        return np.stack(out)

    np.testing.assert_array_equal(rollout(), rollout())


def test_vec_env_renders():
    vec = make_vec_env("random", 2, seed=0, render_mode="rgb_array")
    vec.reset()
    images = vec.get_images()
    assert len(images) == 2 and images[0].shape == (400, 400, 3)


def test_sfm_env_runs():
    vec = make_vec_env("circle_interaction", 4, seed=0, human_model="sfm")
    vec.reset()
    for a in actions(30):
        obs, *_ = vec.step(np.tile(a, (4, 1)))
    assert np.all(np.isfinite(obs))


def test_awareness_reaches_both_env_kinds():
    env = gym.make("sinrl/CircleCrossing-v0", awareness="invisible")
    _, info = env.reset(seed=0)
    assert env.unwrapped.core.sim_config.awareness == "invisible"
    np.testing.assert_array_equal(info["humans"]["awareness"], np.zeros(7))
    vec = make_vec_env("random", 3, seed=1, awareness="courteous")
    vec.reset()
    assert all(np.all(i["humans"]["awareness"] == 0.5) for i in vec.reset_infos)
    with pytest.raises(ValueError, match="valid presets: courteous, mixed, invisible"):
        make_vec_env("random", 2, awareness="polite")
