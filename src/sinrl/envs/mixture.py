"""A training distribution of several scenes: :class:`MixtureVecEnv`.

A run trains on its scenario's own episodes and, with a ``mix``, on other scenes beside them
(walled rooms, recorded crowds, denser crowds): each :class:`MixPart` is a share of the run's
``ppo.n_envs`` environments that run the base simulator settings with the part's overrides.
Every part is its own batched :class:`~sinrl.envs.vec_env.CrowdNavVecEnv` (one scenario, one
human model, one packing of obstacles), so each keeps the simulator's compiled batch step;
the mixture only splits the actions and joins the results. The parts share the observation
and the reward, so the policy sees one environment of ``n_envs`` slots.

Why parts and not one simulator with a scene per environment: the simulator steps one human
model over one agent count and one obstacle capacity; recorded crowds replay tracks, walled
rooms route around walls. Keeping them apart costs nothing (each part is a batch) and needs
no change to the simulator; the price is one simulator call per part and step. Why a run
trains on a mix, and what it measured: ``docs/training.md``, "Through the crowd".
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvStepReturn

from sinrl.configs import check_mapping
from sinrl.envs.action import ActionConfig
from sinrl.envs.observation import ObservationConfig
from sinrl.envs.reward import RewardConfig
from sinrl.envs.vec_env import ACTION_SPACE, CrowdNavVecEnv, OneObject, observation_space
from sinrl.sim import SimConfig
from sinrl.sim.config import with_overrides


@dataclass(frozen=True)
class MixPart:
    """One scene of a training mix.

    Attributes:
        share: the part's share of the run's environments, in ``(0, 1)``.
        sim: simulator settings over the run's own (``{"scenario": "room"}``, ``{"scenario":
            "zara2", "human_model": "replay_reactive"}``); dotted keys as ``--sim`` takes.
    """

    share: float
    sim: Mapping[str, Any]

    def __post_init__(self) -> None:
        if isinstance(self.share, bool) or not isinstance(self.share, int | float) \
                or not 0.0 < self.share < 1.0:
            raise ValueError(f"mix: a part's share must be a number in (0, 1), got "
                             f"{self.share!r}")
        check_mapping(self.sim, "mix part's sim")
        if not self.sim:
            raise ValueError("mix: a part needs sim settings (the run's own scene is the rest "
                             "of the environments)")

    def config(self, base: SimConfig) -> SimConfig:
        """The part's simulator settings: ``base`` with the part's over it (a part that names
        another scenario starts from that scenario's own crowd size)."""
        values = dict(self.sim)
        if "scenario" in values and "n_agents" not in values:
            values["n_agents"] = None
        return with_overrides(base, values)


@dataclass(frozen=True)
class MixConfig:
    """The scenes a run trains on beside its own; the environments left over by the parts'
    shares run the run's own settings (at least one)."""

    parts: tuple[MixPart, ...] = ()

    def __post_init__(self) -> None:
        total = sum(p.share for p in self.parts)
        if total >= 1.0:
            raise ValueError(f"mix: the parts' shares sum to {total:g}; they must leave some "
                             "environments to the run's own scene (sum < 1)")

    def configs(self, base: SimConfig, n_envs: int) -> list[tuple[SimConfig, int]]:
        """``(settings, environments)`` of every part, the run's own first; each gets at
        least one environment.

        Raises:
            ValueError: if ``n_envs`` is too small for the parts, or a part's settings are
                invalid (the message names the setting).
        """
        counts = [max(1, math.floor(p.share * n_envs + 0.5)) for p in self.parts]
        own = n_envs - sum(counts)
        if own < 1:
            raise ValueError(f"mix: {len(self.parts)} parts need more than ppo.n_envs = "
                             f"{n_envs} environments (each part gets at least one and the run's "
                             "own scene at least one)")
        parts = [(part.config(base), count) for part, count in
                 zip(self.parts, counts, strict=True)]
        return [(base, own), *parts]

    def to_dict(self) -> dict[str, Any]:
        return {"parts": [{"share": p.share, "sim": dict(p.sim)} for p in self.parts]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MixConfig:
        data = check_mapping(data, "mix")
        unknown = set(data) - {"parts"}
        if unknown:
            raise ValueError(f"mix: unknown key(s) {sorted(unknown)}; valid: parts")
        parts = data.get("parts", [])
        if not isinstance(parts, list | tuple):
            raise ValueError(f"mix.parts must be a list of {{share, sim}} objects, got "
                             f"{type(parts).__name__}")
        out = []
        for k, part in enumerate(parts):
            part = check_mapping(part, f"mix.parts[{k}]")
            if set(part) != {"share", "sim"}:
                raise ValueError(f"mix.parts[{k}] needs exactly the keys share and sim, got "
                                 f"{sorted(part)}")
            out.append(MixPart(part["share"], part["sim"]))
        return cls(tuple(out))


def make_training_env(sim_config: SimConfig, n_envs: int, seed: int | None,
                      obs_config: ObservationConfig, reward_config: RewardConfig,
                      mix: MixConfig | None = None,
                      action_config: ActionConfig | None = None) -> VecEnv:
    """The environments of a training run: a :class:`CrowdNavVecEnv` of ``sim_config``, or a
    :class:`MixtureVecEnv` of its parts when ``mix`` has any. Environment ``e`` of either is
    seeded with ``seed + e`` on its first reset."""
    if mix is None or not mix.parts:
        env: VecEnv = CrowdNavVecEnv(sim_config, n_envs, obs_config, reward_config,
                                     action_config=action_config)
    else:
        env = MixtureVecEnv([CrowdNavVecEnv(config, count, obs_config, reward_config,
                                            action_config=action_config)
                             for config, count in mix.configs(sim_config, n_envs)])
    if seed is not None:
        env.seed(seed)
    return env


class MixtureVecEnv(OneObject, VecEnv):
    """Several :class:`CrowdNavVecEnv` parts stepped as one ``VecEnv``: environments
    ``offset_k .. offset_k + n_k - 1`` are part ``k``'s (in the order given).

    Args:
        parts: the parts; they must share the observation space.
    """

    def __init__(self, parts: Sequence[CrowdNavVecEnv]) -> None:
        if not parts:
            raise ValueError("MixtureVecEnv needs at least one part")
        space = observation_space(parts[0].core.obs_config)
        if any(p.observation_space != space for p in parts):
            raise ValueError("MixtureVecEnv: the parts' observation spaces differ")
        self.parts = list(parts)
        self.render_mode = None
        self.bounds = np.cumsum([0, *(p.num_envs for p in self.parts)])
        super().__init__(int(self.bounds[-1]), space, ACTION_SPACE)

    def _slices(self) -> Iterable[tuple[CrowdNavVecEnv, slice]]:
        for part, lo, hi in zip(self.parts, self.bounds[:-1], self.bounds[1:], strict=True):
            yield part, slice(int(lo), int(hi))

    def reset(self) -> np.ndarray:
        obs = []
        for part, where in self._slices():
            seeds = self._seeds[where]
            if any(s is not None for s in seeds):
                part._seeds = list(seeds)
            obs.append(part.reset())
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [info for part in self.parts for info in part.reset_infos]
        return np.concatenate(obs)

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        if actions.shape[:1] != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got "
                             f"{actions.shape}")
        for part, where in self._slices():
            part.step_async(actions[where])

    def step_wait(self) -> VecEnvStepReturn:
        results = [part.step_wait() for part in self.parts]
        self.reset_infos = [info for part in self.parts for info in part.reset_infos]
        obs, reward, done, infos = zip(*results, strict=True)
        return (np.concatenate(obs), np.concatenate(reward), np.concatenate(done),
                [info for part in infos for info in part])

    def close(self) -> None:
        for part in self.parts:
            part.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [image for part in self.parts for image in part.get_images()]
