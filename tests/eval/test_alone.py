"""A robot alone (``n_agents = 1``) through both envs, every approach and the metrics."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from sinrl.envs import CrowdNavEnv
from sinrl.eval.evaluate import evaluate
from sinrl.sim import SimConfig
from sinrl.train import get_approach, load_policy
from sinrl.train.approaches import APPROACHES, _carry, resolve_config

ALONE = SimConfig(scenario="circle_crossing", n_agents=1)


def untrained_policy(name):
    approach = get_approach(name)
    if not approach.trainable:
        return load_policy(name)
    config = resolve_config(name, "circle_crossing", 0, 1000, None, "orca", {})
    spec = {"algo": name, "obs_config": config["obs"], **{k: config[k] for k in
                                                          approach.sections if k in config}}
    policy = approach.build(spec)
    policy.spec = spec
    return _carry(policy, approach)


def test_the_single_env_passes_the_checker_alone():
    env = CrowdNavEnv("circle_crossing", n_agents=1)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert info["humans"]["position"].shape == (0, 2)
    assert obs[0] > 0 and not obs[6:].any()  # the goal distance; no human, no mask


@pytest.mark.parametrize("name", list(APPROACHES))
def test_every_approach_runs_and_is_measured_alone(name):
    metrics, ep = evaluate(untrained_policy(name), ALONE, 4, 0, n_envs=2)
    assert metrics["episodes"] == 4 and ep.human_pos.shape[2] == 0
    assert metrics["collision_rate"] == 0.0 and metrics["pv"] == 0
    assert np.isfinite(metrics["dr_mean"]) and metrics["goal_rate"] + metrics["timeout_rate"] == 100
