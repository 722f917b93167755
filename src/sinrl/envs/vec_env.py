"""``CrowdNavVecEnv``: a natively batched Stable-Baselines3 ``VecEnv``.

One call of :meth:`step_wait` steps all environments with compiled kernels; finished
environments are reset at once, as SB3 expects: their last observation goes to
``info["terminal_observation"]``, ``info["TimeLimit.truncated"]`` is ``True`` on a timeout, and
``info["episode_metrics"]`` holds the episode's metrics; ``reset_infos[e]`` holds the info of
the state each environment was last reset to.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from sinrl.envs.action import ActionConfig
from sinrl.envs.core import CrowdNavCore
from sinrl.envs.observation import CLIP, ObservationConfig
from sinrl.envs.render import render_frame
from sinrl.envs.reward import RewardConfig
from sinrl.sim import TIMEOUT, SimConfig


def observation_space(config: ObservationConfig) -> gym.spaces.Box:
    """The flat observation space (see :mod:`sinrl.envs.observation`)."""
    return gym.spaces.Box(-4.0, CLIP, (config.size,), np.float32)


ACTION_SPACE = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


class OneObject:
    """The ``VecEnv`` attribute calls of a batch that is one object, not ``n`` copies: every
    environment index answers with the batch's own attribute (SB3's indices kept for the
    number of answers)."""

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        method = getattr(self, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class CrowdNavVecEnv(OneObject, VecEnv):
    """``n_envs`` crowd-navigation environments stepped together.

    Args:
        sim_config, obs_config, reward_config: the configuration of each room.
        action_config: how actions become commands (a residual on a planner's, or direct).
        n_envs: number of environments.
        render_mode: ``None`` or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, sim_config: SimConfig, n_envs: int,
                 obs_config: ObservationConfig | None = None,
                 reward_config: RewardConfig | None = None,
                 render_mode: str | None = None,
                 action_config: ActionConfig | None = None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        self.core = CrowdNavCore(sim_config, n_envs, obs_config, reward_config, action_config)
        self.render_mode = render_mode
        self._actions: np.ndarray | None = None
        #: ``None`` (each env draws its episodes from its own generator, SB3's convention),
        #: or a function of the envs about to start an episode -> one seed for each: their
        #: episodes then depend on those seeds alone (evaluation: per-episode seeds)
        self.episode_seeds: Callable[[list[int]], list[Any]] | None = None
        self._was_reset = False
        super().__init__(n_envs, observation_space(self.core.obs_config), ACTION_SPACE)

    def reset(self) -> np.ndarray:
        self._was_reset = True
        if any(s is not None for s in self._seeds):
            self.core.seed(self._seeds)
        self.core.reset(None, self._episode_seeds(range(self.num_envs)))
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = self.core.infos(None)
        return self.core.observe()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if not self._was_reset:
            raise RuntimeError("CrowdNavVecEnv: call reset() before the first step()")
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        result = self.core.step(self._actions)
        self._actions = None
        done = result.events != 0
        infos = self.core.infos(result)
        obs = result.obs
        ended = np.flatnonzero(done)
        if ended.size:
            for e in ended.tolist():
                infos[e]["terminal_observation"] = obs[e].copy()
                infos[e]["TimeLimit.truncated"] = bool(result.events[e] == TIMEOUT)
                infos[e]["episode_metrics"] = self.core.episode_metrics(e, int(result.events[e]))
            self.core.reset(ended, self._episode_seeds(ended.tolist()))
            for e, info in zip(ended, self.core.infos(None, ended), strict=True):
                self.reset_infos[e] = info
            obs = self.core.observe()
        return obs, result.reward, done, infos

    def _episode_seeds(self, envs: Iterable[int]) -> list[Any] | None:
        return None if self.episode_seeds is None else self.episode_seeds(list(envs))

    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [render_frame(self.core.sim.state, e) for e in range(self.num_envs)]
