"""Operation counts of the PPO policies for the energy estimate (``docs/decisions.md``,
Energy): each approach's registry entry names its counter as ``count_ops(policy, obs) ->
OpCounts``, and :mod:`sinrl.eval.energy` turns the counts into energy per device.

* :func:`spiking_ops`: events of the deployed spiking path SFE -> SAN
  (:func:`sinrl.snn.counting.count_events`);
* :func:`dense_ops`: MACs and unit updates of SI-PPO's LSTM and MLPs.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from sinrl.envs.observation import ObservationConfig, split_observation
from sinrl.snn.counting import EventCounts, OpCounts, count_events
from sinrl.snn.networks import spiking_path


def spiking_counts(policy, obs: np.ndarray, batch: int = 1024) -> EventCounts:
    """Event counts of the deployed spiking path SFE -> SAN on every row of ``obs``."""
    extractor, heads = policy.features_extractor, policy.mlp_extractor
    path = spiking_path(extractor.sfe, heads.san)
    parts = []
    for lo in range(0, len(obs), batch):
        x = torch.as_tensor(obs[lo:lo + batch])
        _, mask = extractor(x)
        bins = mask.sum(1).clamp(min=1).long() + heads.config.delay
        parts.append(count_events(path, lambda x=x: heads.san(extractor(x)[0]), bins))
    return _concat(parts)


def _concat(parts: list[EventCounts]) -> EventCounts:
    steps = max(p.events.shape[-1] for p in parts)
    events = torch.cat([F.pad(p.events, (0, steps - p.events.shape[-1])) for p in parts])
    first = parts[0]
    return EventCounts(first.names, events, first.fan_out, first.neurons,
                       torch.cat([p.bins for p in parts]),
                       torch.cat([p.synops_neuromorphic for p in parts]),
                       torch.cat([p.synops_conventional for p in parts]),
                       torch.cat([p.neuron_updates for p in parts]))


def dense_ops(policy, obs: np.ndarray) -> OpCounts:
    """Conventional cost of SI-PPO on every row of ``obs``: MACs of its LSTM and MLPs as
    synaptic operations, hidden units × steps as neuron updates, per inference."""
    ext = policy.features_extractor
    cfg: ObservationConfig = ext.obs_config
    _, _, mask = split_observation(obs, cfg)
    steps = np.maximum(mask.sum(1), 1)
    lstm = ext.lstm
    h, inp = lstm.hidden_size, lstm.input_size
    lstm_macs = 4 * h * (inp + h)
    linears = [m for m in policy.mlp_extractor.policy_net if hasattr(m, "weight")]
    mlp_macs = sum(m.weight.numel() for m in linears) + policy.action_net.weight.numel()
    mlp_units = sum(m.weight.shape[0] for m in linears) + policy.action_net.weight.shape[0]
    synops = steps * lstm_macs + mlp_macs
    updates = steps * 4 * h + mlp_units
    return OpCounts("dense", synops.astype(float), updates.astype(float))


def spiking_ops(policy, obs: np.ndarray) -> OpCounts:
    """:func:`spiking_counts` as the energy estimate takes them."""
    return spiking_counts(policy, obs).op_counts()
