"""SI-PPO's feature extractor: an LSTM over the humans, farthest first (Everett et al. 2021).

The robot's observation is concatenated to the LSTM's last hidden state. Each sample's valid
humans are reversed (the observation sorts them closest first) and the output is read at the
last valid step, so the LSTM never sees padding.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sinrl.envs.observation import ObservationConfig, split_observation


def farthest_first(humans: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Reverse each sample's valid humans; returns the sequence and ``n_valid - 1`` indices."""
    n_valid = mask.sum(1).long().clamp(min=1)
    j = torch.arange(humans.shape[1], device=humans.device)[None]
    idx = torch.where(j < n_valid[:, None], n_valid[:, None] - 1 - j, j)
    seq = torch.gather(humans, 1, idx[:, :, None].expand_as(humans))
    return seq, n_valid - 1


class LSTMFeaturesExtractor(BaseFeaturesExtractor):
    """``[robot (6), h_LSTM (hidden)]`` from the flat observation."""

    def __init__(self, observation_space: gym.spaces.Box, obs_config: dict[str, Any],
                 hidden_size: int = 128) -> None:
        self.obs_config = ObservationConfig.from_dict(obs_config)
        super().__init__(observation_space,
                         features_dim=self.obs_config.robot_features + hidden_size)
        self.lstm = nn.LSTM(self.obs_config.human_features, hidden_size, batch_first=True)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        robot, humans, mask = split_observation(obs, self.obs_config)
        keep = max(int(mask.sum(1).max().item()), 1)
        seq, last = farthest_first(humans[:, :keep], mask[:, :keep])
        out, _ = self.lstm(seq)
        h = out[torch.arange(out.shape[0], device=out.device), last]
        return torch.cat([robot, h], dim=1)
