import json
from pathlib import Path

import numpy as np
import pytest
import torch

import sinrl
from sinrl.envs import ObservationConfig, split_observation

# a copy of ../shared/golden (lava-dl 0.6.0 golden vectors; see data/README.md)
GOLDEN = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def golden():
    data = np.load(GOLDEN / "lava_dl_golden.npz")
    params = json.loads((GOLDEN / "lava_dl_golden.json").read_text())
    return {k: data[k] for k in data.files}, params


@pytest.fixture(scope="session")
def observation_batch():
    """``make(n_envs, seed, steps)``: ``(robot, humans, mask)`` of ``n_envs`` random-scenario
    observations after ``steps`` random actions."""
    return _observation_batch


@pytest.fixture(scope="module")
def batch(observation_batch):
    """24 observations, some with fewer humans (padding), one with none."""
    robot, humans, mask = observation_batch(24, seed=4, steps=8)
    mask = mask.clone()
    mask[:6, 4:] = 0
    mask[6] = 0
    return robot, humans * mask[:, :, None], mask


def _observation_batch(n_envs: int, seed: int, steps: int):
    env = sinrl.make_vec_env("random", n_envs, seed=seed)
    obs = env.reset()
    for _ in range(steps):
        obs, *_ = env.step(env.action_space.sample()[None].repeat(n_envs, 0))
    return split_observation(torch.tensor(obs), ObservationConfig())
