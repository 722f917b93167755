"""Bad input gets a ValueError that names the value and the valid choices or range."""

import numpy as np
import pytest

from sinrl.envs import CrowdNavEnv, make_vec_env
from sinrl.sim import SimConfig


def test_unknown_scenario():
    with pytest.raises(ValueError, match=r"unknown scenario 'no_such_scene'.*circle_crossing"):
        make_vec_env("no_such_scene", 2)


def test_unknown_human_model():
    with pytest.raises(ValueError, match=r"unknown human_model 'boids'.*orca, sfm"):
        CrowdNavEnv("random", human_model="boids")


@pytest.mark.parametrize("n", [0, -3])
def test_bad_n_envs(n):
    with pytest.raises(ValueError, match=r"n_envs must be an integer >= 1"):
        make_vec_env("random", n)


@pytest.mark.parametrize(("field", "value", "message"), [
    ("radius", -0.3, r"radius must be in \(0.0"),
    ("v_pref_range", (-1.0, 1.0), r"v_pref_range\[0\] must be in \[0.0"),
    ("proxemic_range", (0.3, -0.7), r"proxemic_range\[1\] must be in"),
    ("v_pref_range", (1.0, 0.5), r"low <= high"),
    ("n_agents", 0, r"n_agents must be in \[1"),
    ("n_agents", 10**9, r"n_agents must be in \[1, 1000\]"),
    ("dt", float("nan"), r"dt must be in"),
])
def test_bad_sim_config(field, value, message):
    with pytest.raises(ValueError, match=message):
        SimConfig(**{field: value})


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_in_vec_env(bad):
    vec = make_vec_env("random", 2, seed=0)
    vec.reset()
    with pytest.raises(ValueError, match=r"action must be finite.*\[-1, 1\]"):
        vec.step(np.array([[0.0, 0.0], [bad, 0.0]], np.float32))


def test_non_finite_action_in_gym_env():
    env = CrowdNavEnv("random")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([np.nan, 0.0]))


def test_wrong_action_shape():
    vec = make_vec_env("random", 2, seed=0)
    vec.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        vec.step(np.zeros((3, 2), np.float32))


def test_unknown_render_mode():
    with pytest.raises(ValueError, match="render_mode"):
        CrowdNavEnv("random", render_mode="human")


def test_stepping_before_reset_is_a_clear_error():
    vec = make_vec_env("random", 2, seed=0)
    with pytest.raises(RuntimeError, match=r"call reset\(\) before the first step"):
        vec.step(np.zeros((2, 2), np.float32))
    env = CrowdNavEnv("random")
    with pytest.raises(RuntimeError, match="has not started; call reset"):
        env.step(np.zeros(2, np.float32))


def test_a_single_env_refuses_to_step_past_its_episode():
    env = CrowdNavEnv("circle_crossing", awareness="invisible")
    env.reset(seed=3)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
    with pytest.raises(RuntimeError, match=rf"has ended \({info['event']}\); call reset"):
        env.step(np.array([1.0, 0.0], np.float32))
    env.reset(seed=4)
    env.step(np.array([1.0, 0.0], np.float32))  # a new episode steps again


@pytest.mark.parametrize("seed", [2**64, -1, True, 1.5])
def test_reset_refuses_seeds_gymnasium_refuses(seed):
    import gymnasium as gym

    env = gym.make("sinrl/CircleCrossing-v0")
    with pytest.raises(ValueError, match="reset"):
        env.reset(seed=seed)


def test_a_single_env_takes_one_action_of_its_space_shape():
    import gymnasium as gym
    import numpy as np

    env = gym.make("sinrl/CircleCrossing-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(np.zeros((1, 2)))
    env.step(np.zeros(2))
