"""Gymnasium and Stable-Baselines3 environments over the batched simulator."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from sinrl.envs.action import ActionConfig
from sinrl.envs.core import CrowdNavCore, StepResult, to_command
from sinrl.envs.gym_env import CrowdNavEnv
from sinrl.envs.observation import ObservationConfig, split_observation
from sinrl.envs.reward import TERMS, RewardConfig, reward_terms
from sinrl.envs.vec_env import CrowdNavVecEnv
from sinrl.sim import SCENARIOS, AwarenessMix, SimConfig


def env_id(scenario: str) -> str:
    """The Gymnasium id of a scenario: ``circle_crossing`` -> ``sinrl/CircleCrossing-v0``."""
    return "sinrl/" + "".join(part.capitalize() for part in scenario.split("_")) + "-v0"


#: Registered Gymnasium ids and their scenarios, one per scenario of the simulator (kept up
#: to date by :func:`register_envs`).
ENV_IDS: dict[str, str] = {}


def make_vec_env(scenario: str, n_envs: int, seed: int | None = None, human_model: str = "orca",
                 awareness: str | AwarenessMix = "mixed", max_humans: int = 9,
                 n_agents: int | None = None,
                 render_mode: str | None = None, sim_config: SimConfig | None = None,
                 obs_config: ObservationConfig | None = None,
                 reward_config: RewardConfig | None = None,
                 action_config: ActionConfig | None = None) -> CrowdNavVecEnv:
    """A batched SB3 VecEnv of ``n_envs`` environments of ``scenario``.

    Environment ``e`` is seeded with ``seed + e`` on the first ``reset()`` (SB3 convention).
    ``awareness`` is how much the humans yield to the robot (:mod:`sinrl.sim.awareness`).
    ``sim_config``/``obs_config`` override ``scenario``, ``human_model``, ``awareness``,
    ``n_agents`` and ``max_humans`` when given; ``action_config`` makes the action a residual
    on a planner's (:mod:`sinrl.envs.action`).
    """
    if isinstance(n_envs, bool) or not isinstance(n_envs, int | np.integer) or n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    sim_config = sim_config or SimConfig(scenario=scenario, human_model=human_model,
                                         awareness=awareness, n_agents=n_agents)
    obs_config = obs_config or ObservationConfig(max_humans=max_humans)
    env = CrowdNavVecEnv(sim_config, int(n_envs), obs_config, reward_config, render_mode,
                         action_config)
    if seed is not None:
        env.seed(seed)
    return env


def register_envs() -> dict[str, str]:
    """Register every scenario of :data:`sinrl.sim.SCENARIOS` with Gymnasium (idempotent:
    call it again after registering a scenario at run time); returns :data:`ENV_IDS`."""
    for scenario in SCENARIOS:
        name = env_id(scenario)
        ENV_IDS[name] = scenario
        if name not in gym.registry:
            gym.register(name, entry_point="sinrl.envs.gym_env:CrowdNavEnv",
                         kwargs={"scenario": scenario})
    return ENV_IDS


__all__ = [
    "ENV_IDS", "TERMS", "ActionConfig", "CrowdNavCore", "CrowdNavEnv", "CrowdNavVecEnv",
    "ObservationConfig", "RewardConfig", "StepResult", "make_vec_env", "register_envs",
    "reward_terms", "split_observation", "to_command",
]
