"""Hybrid PPO policy: spiking feature extractor + spiking actor, ANN critic (paper Fig. 1).

Plugged into Stable-Baselines3 at its two plug points:

* :class:`SpikingFeaturesExtractor` (the SFE): observation ``(B, D)`` -> temporal features
  ``(B, W, T)`` with the humans' mask, trimmed to the largest number of humans present in
  the batch (padding changes nothing, so trimming it only saves time);
* :meth:`SpikingActorCriticPolicy._build_mlp_extractor`: :class:`SpikingActorCritic`, whose
  actor is the SAN (its decoded output *is* the action mean, so ``action_net`` is the
  identity) and whose critic decodes the SFE output and runs an MLP.

Every forward is a full, stateless pass over the human axis, so PPO's minibatch re-evaluation
is exact. The SD policy skips the blocks where it can (the same numbers, a fraction of the
torch operations; ``docs/threads.md``): while the weights are frozen and autograd is off
(rollouts, evaluations) ``forward`` / ``get_distribution`` / ``predict_values`` take
:class:`~sinrl.snn.inference.SDInference`; with autograd on (the PPO update's
``evaluate_actions``, the imitation's :meth:`SpikingActorCriticPolicy.latents`) they take the
fused path :func:`~sinrl.snn.sd_path.sd_path`. CUBA policies always run the blocks.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sinrl.envs.observation import ObservationConfig, split_observation
from sinrl.policies.bounds import bounded
from sinrl.snn.blocks import Synapse
from sinrl.snn.config import SNNConfig
from sinrl.snn.inference import SDInference
from sinrl.snn.networks import (
    SpikingActorNetwork,
    SpikingFeatureExtractor,
    decode_features,
    stack_agents,
    valid_window,
)
from sinrl.snn.neurons import compiled
from sinrl.snn.sd_path import fused_blocks, sd_path


def trim_padding(humans: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Drop the trailing slots that are padding in every sample (at least one slot stays)."""
    keep = max(int(mask.sum(1).max().item()), 1)
    return humans[:, :keep], mask[:, :keep]


def mlp(sizes: list[int], activation: type[nn.Module] = nn.Tanh) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), activation()]
    return nn.Sequential(*layers)


class SpikingFeaturesExtractor(BaseFeaturesExtractor):
    """SFE as an SB3 features extractor; returns ``(features (B, W, T), mask (B, H'))``."""

    def __init__(self, observation_space: gym.spaces.Box, obs_config: dict[str, Any],
                 snn_config: dict[str, Any]) -> None:
        self.obs_config = ObservationConfig.from_dict(obs_config)
        self.snn_config = SNNConfig.from_dict(snn_config)
        width = self.snn_config.sfe_layers[-1]
        super().__init__(observation_space, features_dim=width)
        inputs = self.obs_config.robot_features + self.obs_config.human_features
        self.sfe = SpikingFeatureExtractor(inputs, self.snn_config)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        robot, humans, mask = split_observation(obs, self.obs_config)
        humans, mask = trim_padding(humans, mask)
        return self.sfe(stack_agents(robot, humans, mask, self.snn_config.delay)), mask


class SpikingActorCritic(nn.Module):
    """The SAN (actor, spiking) and the ANN critic (decoder + MLP) on the SFE's output."""

    def __init__(self, snn_config: SNNConfig, critic_arch: list[int],
                 action_bias_init: list[float] | None = None) -> None:
        super().__init__()
        self.config = snn_config
        width = snn_config.sfe_layers[-1]
        self.san = SpikingActorNetwork(width, snn_config)
        # the action layer starts with zero weights and a set bias (PD; SB3 gives its action
        # layer a 0.01 gain): the first policy drives straight ahead whatever it sees
        out = self.san.blocks[-1]
        nn.init.zeros_(out.synapse.weight)
        with torch.no_grad():
            out.bias.copy_(torch.as_tensor(action_bias_init or [0.0] * snn_config.action_dim))
        self.critic = mlp([width, *critic_arch])
        self.latent_dim_pi = snn_config.action_dim
        self.latent_dim_vf = critic_arch[-1] if critic_arch else width

    def forward_actor(self, features: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        h, mask = features
        return self.san.mean(h, valid_window(mask, self.config.delay, h.shape[-1]))

    def forward_critic(self, features: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        h, mask = features
        window = valid_window(mask, self.config.sfe_delay, h.shape[-1])
        return self.critic(decode_features(h, window, self.config.neuron))

    def forward(self, features):
        return self.forward_actor(features), self.forward_critic(features)


class BoundedMean:
    """Mixin for SB3 ``ActorCriticPolicy`` subclasses: the action mean's gradient carries the
    bounds loss :func:`~sinrl.policies.bounds.bounded` with coefficient ``bounds_coef``."""

    bounds_coef: float = 0.0

    def _get_action_dist_from_latent(self, latent_pi: torch.Tensor):
        mean = bounded(self.action_net(latent_pi), self.bounds_coef)
        return self.action_dist.proba_distribution(mean, self.log_std)


class SpikingActorCriticPolicy(BoundedMean, ActorCriticPolicy):
    """``ActorCriticPolicy`` with the SFE, the SAN and the ANN critic.

    Args:
        obs_config, snn_config: dicts of :class:`ObservationConfig` and :class:`SNNConfig`.
        critic_arch: hidden sizes of the critic MLP (tanh), PD ``[128, 128]``.
    """

    #: what it acts on (declared; read by the rollout): observations or the simulator state
    acts_on = "observation"

    def __init__(self, observation_space: gym.spaces.Box, action_space: gym.spaces.Box,
                 lr_schedule, obs_config: dict[str, Any] | None = None,
                 snn_config: dict[str, Any] | None = None,
                 critic_arch: list[int] | None = None,
                 action_bias_init: list[float] | None = None, bounds_coef: float = 0.0,
                 **kwargs: Any) -> None:
        self.bounds_coef = bounds_coef
        self.obs_config = obs_config or {}
        self.snn_config = snn_config or {}
        self.critic_arch = list(critic_arch or [128, 128])
        self.action_bias_init = list(action_bias_init or [0.0, 0.0])
        kwargs["log_std_init"] = as_log_std(kwargs.get("log_std_init", 0.0))
        kwargs.setdefault("features_extractor_class", SpikingFeaturesExtractor)
        kwargs.setdefault("features_extractor_kwargs", {"obs_config": self.obs_config,
                                                        "snn_config": self.snn_config})
        self._synapses: tuple[Synapse, ...] | None = None  # the spiking path's, once built
        self._plan: tuple[tuple[torch.Tensor, ...], SDInference] | None = None
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = SpikingActorCritic(self.features_extractor.snn_config,
                                                self.critic_arch, self.action_bias_init)

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        self.action_net = nn.Identity()  # the SAN's decoded output is the action mean
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(obs_config=self.obs_config, snn_config=self.snn_config,
                    critic_arch=self.critic_arch, action_bias_init=self.action_bias_init,
                    bounds_coef=self.bounds_coef)
        return data

    # -- inference: SB3's forward / get_distribution / predict_values, with the lean SD path
    def forward(self, obs: torch.Tensor, deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        lean = self._lean_latents(obs)
        if lean is None:
            return super().forward(obs, deterministic)
        latent_pi, latent_vf = lean
        distribution = self._get_action_dist_from_latent(latent_pi)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        return actions.reshape((-1, *self.action_space.shape)), self.value_net(latent_vf), log_prob

    def get_distribution(self, obs: torch.Tensor):
        lean = self._lean_latents(obs)
        if lean is None:
            return super().get_distribution(obs)
        return self._get_action_dist_from_latent(lean[0])

    def predict_values(self, obs: torch.Tensor) -> torch.Tensor:
        lean = self._lean_latents(obs)
        if lean is None:
            return super().predict_values(obs)
        return self.value_net(lean[1])

    def evaluate_actions(self, obs: torch.Tensor, actions: torch.Tensor
                         ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        lean = self._lean_latents(obs)
        if lean is None:
            return super().evaluate_actions(obs, actions)
        distribution = self._get_action_dist_from_latent(lean[0])
        return (self.value_net(lean[1]), distribution.log_prob(actions),
                distribution.entropy())

    def latents(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(latent_pi, latent_vf)`` of observations ``(B, D)``: the action mean ``(B, 2)``
        and the critic's last hidden layer, by the lean or fused SD path where it applies,
        else by the blocks (for trainers other than PPO's, e.g. the imitation)."""
        lean = self._lean_latents(obs)
        if lean is not None:
            return lean
        return self.mlp_extractor(self.extract_features(obs))

    def _lean_latents(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor] | None:
        """``(action mean, critic latent)`` of an SD policy without the blocks: while autograd
        is on (the PPO update), the fused path :func:`~sinrl.snn.sd_path.sd_path`; while the
        weights are frozen (:func:`~sinrl.snn.blocks.frozen_weights`: a rollout, an
        evaluation), :class:`~sinrl.snn.inference.SDInference`. ``None`` where the blocks
        must run (CUBA neurons, a learnable threshold, inference with unfrozen weights, a
        policy off the CPU: both paths are numpy)."""
        extractor = self.features_extractor
        if not compiled(obs):
            return None
        if torch.is_grad_enabled():
            sfe, san = list(extractor.sfe.blocks), list(self.mlp_extractor.san.blocks)
            if not fused_blocks(sfe, san):
                return None
            path = partial(sd_path, sfe, san)
        else:
            path = self._inference_plan()
            if path is None:
                return None
        robot, humans, mask = split_observation(obs.float(), extractor.obs_config)
        mean, decoded = path(robot, humans, mask)
        return mean, self.mlp_extractor.critic(decoded)

    def _inference_plan(self) -> SDInference | None:
        if self.features_extractor.snn_config.neuron != "sd":
            return None
        sfe, san = self.features_extractor.sfe.blocks, self.mlp_extractor.san.blocks
        if self._synapses is None:
            self._synapses = tuple(m for m in (*sfe.modules(), *san.modules())
                                   if isinstance(m, Synapse))
        frozen = tuple(s.frozen for s in self._synapses)
        if any(w is None for w in frozen):
            return None
        if self._plan is None or any(a is not b for a, b in zip(self._plan[0], frozen,
                                                                strict=True)):
            self._plan = (frozen, SDInference.from_blocks(list(sfe), list(san)))
        return self._plan[1]


def as_log_std(value: float | list[float] | torch.Tensor) -> float | torch.Tensor:
    """SB3 multiplies ``ones(action_dim)`` by ``log_std_init``: a per-dimension list works
    once it is a tensor."""
    return torch.as_tensor(value, dtype=torch.float32) if isinstance(value, list | tuple) \
        else value


class SIPPOPolicy(BoundedMean, ActorCriticPolicy):
    """SI-PPO: SB3's ``ActorCriticPolicy`` (LSTM features extractor given in the kwargs) with
    a per-dimension initial log-std and an initial action bias, as the spiking policies."""

    #: what it acts on (declared; read by the rollout): observations or the simulator state
    acts_on = "observation"

    def __init__(self, observation_space: gym.spaces.Box, action_space: gym.spaces.Box,
                 lr_schedule, action_bias_init: list[float] | None = None,
                 bounds_coef: float = 0.0, **kwargs: Any) -> None:
        self.bounds_coef = bounds_coef
        self.action_bias_init = list(action_bias_init or [0.0, 0.0])
        kwargs["log_std_init"] = as_log_std(kwargs.get("log_std_init", 0.0))
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        with torch.no_grad():
            self.action_net.bias.copy_(torch.as_tensor(self.action_bias_init))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(action_bias_init=self.action_bias_init, bounds_coef=self.bounds_coef)
        return data
