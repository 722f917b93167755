"""``CrowdNavEnv``: one crowd-navigation environment with the Gymnasium API.

It runs the same :class:`~sinrl.envs.core.CrowdNavCore` as the batched VecEnv with ``E = 1``,
and draws every random number from ``self.np_random``: ``reset(seed=s)`` replays the episodes
of environment ``e`` of a ``CrowdNavVecEnv`` seeded with ``s - e``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from sinrl.configs import check_seed
from sinrl.envs.action import ActionConfig
from sinrl.envs.core import CrowdNavCore, plain_info
from sinrl.envs.observation import ObservationConfig
from sinrl.envs.render import render_frame
from sinrl.envs.reward import RewardConfig
from sinrl.envs.vec_env import ACTION_SPACE, observation_space
from sinrl.sim import EVENT_NAMES, RUNNING, TIMEOUT, AwarenessMix, SimConfig


class CrowdNavEnv(gym.Env):
    """Socially integrated robot navigation among humans (docs/decisions.md).

    Args:
        scenario: ``circle_interaction``, ``circle_crossing`` or ``random``.
        human_model: ``orca`` or ``sfm``.
        awareness: how much the humans yield to the robot, a preset name (``courteous``,
            ``mixed``, ``invisible``) or an :class:`~sinrl.sim.awareness.AwarenessMix`.
        max_humans: observation slots (padding is masked).
        n_agents: robot + humans; ``None`` for the scenario's default.
        render_mode: ``None`` or ``"rgb_array"``.
        sim_config, obs_config, reward_config: full configurations (override the above).
        action_config: how actions become commands (:mod:`sinrl.envs.action`).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, scenario: str = "circle_crossing", human_model: str = "orca",
                 awareness: str | AwarenessMix = "mixed", max_humans: int = 9,
                 n_agents: int | None = None, render_mode: str | None = None,
                 sim_config: SimConfig | None = None, obs_config: ObservationConfig | None = None,
                 reward_config: RewardConfig | None = None,
                 action_config: ActionConfig | None = None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        sim_config = sim_config or SimConfig(scenario=scenario, human_model=human_model,
                                             awareness=awareness, n_agents=n_agents)
        obs_config = obs_config or ObservationConfig(max_humans=max_humans)
        self.core = CrowdNavCore(sim_config, 1, obs_config, reward_config, action_config)
        self.observation_space = observation_space(obs_config)
        self.action_space = ACTION_SPACE
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / sim_config.dt)}
        self._ended: str | None = "not started"  # set: why step() must wait for reset()

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:  # Gymnasium's rule: a non-negative integer (not a bool)
            check_seed(seed, "reset(seed=...)")
        super().reset(seed=seed)
        self.core.sim.rngs = [self.np_random]
        self.core.reset()
        self._ended = None
        return self.core.observe()[0], plain_info(self.core.infos(None)[0])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._ended is not None:
            raise RuntimeError(f"CrowdNavEnv.step(): the episode has {self._ended}; call "
                               "reset() first")
        action = np.asarray(action)
        if action.shape != (2,):
            raise ValueError(f"action must have shape (2,) (the action space's), got "
                             f"{action.shape}")
        result = self.core.step(action.reshape(1, 2))
        event = int(result.events[0])
        info = plain_info(self.core.infos(result)[0])
        if event != RUNNING:
            info["episode_metrics"] = self.core.episode_metrics(0, event)
            self._ended = f"ended ({EVENT_NAMES[event]})"
        terminated = event not in (RUNNING, TIMEOUT)
        truncated = event == TIMEOUT
        return result.obs[0], float(result.reward[0]), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return render_frame(self.core.sim.state, 0)
        return None


__all__ = ["CrowdNavEnv"]
