"""The spiking feature extractor (SFE), the spiking actor (SAN) and the critic's decoder.

The SFE puts the humans on the SNN's time axis (paper §"Neuromorphic Encoding"): time bin
``t`` carries the robot's observation stacked on the ``t``-th closest human's, ``(B, H_in, T)``
with ``H_in = 6 + F``. Padding slots come last (the observation sorts humans closest first), so
causal spiking layers leave the valid bins untouched by padding; every decoder averages over
valid bins only.

CUBA delay (``docs/decisions.md``, Networks): each :class:`~sinrl.snn.blocks.CubaDense`
shifts its output by one bin, so with ``L`` such blocks in the path the actor's output for the
first human appears at bin ``L``. ``stack_agents`` appends ``L`` empty bins after the last
human and the decoders average over bins ``[L, L + n_valid)``, the bins whose values carry
every valid human's input.
SD blocks have no delay (``L = 0``).
"""

from __future__ import annotations

import torch
from torch import nn

from sinrl.snn.blocks import CubaDense, CubaReadout, SDDense, SDInput, SDOutput
from sinrl.snn.config import SNNConfig
from sinrl.snn.counting import EventCounts, count_events
from sinrl.snn.neurons import time_last
from sinrl.snn.windows import accumulated_mean, valid_window, window_mean


def stack_agents(robot: torch.Tensor, humans: torch.Tensor, mask: torch.Tensor,
                 extra_bins: int = 0) -> torch.Tensor:
    """The SFE input ``(B, 6 + F, H + extra_bins)``.

    Args:
        robot: ``(B, 6)``; humans: ``(B, H, F)`` closest first; mask: ``(B, H)`` 1 for a real
            human. Padded and extra bins are all zeros, except that bin 0 always carries the
            robot's observation (:func:`robot_bins`).
    """
    b, h, _ = humans.shape
    seen = robot_bins(mask)
    cols = torch.cat([robot[:, None, :] * seen[:, :, None], humans * mask[:, :, None]], dim=2)
    cols = cols.transpose(0, 1)  # (H, B, 6 + F), time first
    if extra_bins:
        cols = torch.cat([cols, cols.new_zeros(extra_bins, b, cols.shape[2])], dim=0)
    return time_last(cols.contiguous())


def robot_bins(mask: torch.Tensor) -> torch.Tensor:
    """``(B, H)`` where the robot's observation enters: the valid humans' bins, and bin 0
    also when no human is present, so that a robot alone still sees its goal
    (``docs/generalization.md``)."""
    seen = mask.clone()
    seen[:, :1] = 1.0
    return seen


class SpikingFeatureExtractor(nn.Module):
    """SFE: ``(B, H_in, T)`` input to ``(B, width, T)`` events (SD) or spikes (CUBA)."""

    def __init__(self, in_features: int, config: SNNConfig) -> None:
        super().__init__()
        p, q = config.sfe, config.quantized
        blocks: list[nn.Module] = []
        width = in_features
        if config.neuron == "sd":
            blocks.append(SDInput(p.threshold, p.tau_grad, p.scale_grad, quantized=q))
            for w in config.sfe_layers:
                blocks.append(SDDense(width, w, p.threshold, p.tau_grad, p.scale_grad,
                                      quantized=q, fixed_point=config.fixed_point))
                width = w
        else:
            for w in config.sfe_layers:
                blocks.append(CubaDense(width, w, p.threshold, p.current_decay, p.voltage_decay,
                                        p.tau_grad, p.scale_grad, config.graded_spike,
                                        quantized=q))
                width = w
        self.blocks = nn.Sequential(*blocks)
        self.in_features, self.out_features = in_features, width

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.blocks(x)


class SpikingActorNetwork(nn.Module):
    """SAN: the SFE's temporal features to ``(B, action_dim, T)`` output values per bin.

    SD ends in a sigma output block, CUBA in a non-spiking leaky readout; :meth:`mean`
    averages the output over the valid window to give the action mean.
    """

    def __init__(self, in_features: int, config: SNNConfig) -> None:
        super().__init__()
        p, q = config.san, config.quantized
        blocks: list[nn.Module] = []
        width = in_features
        for w in config.san_layers:
            if config.neuron == "sd":
                blocks.append(SDDense(width, w, p.threshold, p.tau_grad, p.scale_grad,
                                      quantized=q, fixed_point=config.fixed_point))
            else:
                blocks.append(CubaDense(width, w, p.threshold, p.current_decay, p.voltage_decay,
                                        p.tau_grad, p.scale_grad, config.graded_spike,
                                        quantized=q))
            width = w
        if config.neuron == "sd":
            blocks.append(SDOutput(width, config.action_dim, bias=True,
                                   weight_exponent=config.readout_exponent))
        else:
            blocks.append(CubaReadout(width, config.action_dim, p.current_decay,
                                      p.voltage_decay, bias=True, quantized=q,
                                      weight_exponent=config.readout_exponent))
        self.blocks = nn.Sequential(*blocks)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.blocks(features)

    def mean(self, features: torch.Tensor, window: torch.Tensor) -> torch.Tensor:
        """``window_mean(self(features), window)`` ``(B, action_dim)``; the output block
        averages its input first where it is linear (SD's sigma readout)."""
        *hidden, out = self.blocks
        for block in hidden:
            features = block(features)
        return out.window_mean(features, window)


def decode_features(features: torch.Tensor, window: torch.Tensor, neuron: str) -> torch.Tensor:
    """The critic's decoder: ``(B, width)`` floats from the SFE output ``(B, width, T)``.

    SD: mean over the window of the reconstructed activation (``cumsum`` of the delta
    events); CUBA: mean firing rate over the window.
    """
    if neuron == "sd":
        return accumulated_mean(features, window)
    return window_mean(features, window)


class SpikingActor(nn.Module):
    """The deployed spiking path SFE -> SAN: observation parts in, action mean out.

    Args:
        robot_features, human_features: sizes of the robot part (6) and of one human (F).
        config: neuron type, parameters and widths.
    """

    def __init__(self, robot_features: int, human_features: int, config: SNNConfig) -> None:
        super().__init__()
        self.config = config
        self.sfe = SpikingFeatureExtractor(robot_features + human_features, config)
        self.san = SpikingActorNetwork(self.sfe.out_features, config)

    def features(self, robot: torch.Tensor, humans: torch.Tensor,
                 mask: torch.Tensor) -> torch.Tensor:
        """SFE output ``(B, width, H + delay)``."""
        return self.sfe(stack_agents(robot, humans, mask, self.config.delay))

    def forward(self, robot: torch.Tensor, humans: torch.Tensor,
                mask: torch.Tensor) -> torch.Tensor:
        """Action mean ``(B, action_dim)``."""
        features = self.features(robot, humans, mask)
        window = valid_window(mask, self.config.delay, features.shape[-1])
        # every block runs bin by bin (not ``san.mean``): the event counters hook each block
        return window_mean(self.san(features), window)

    def count(self, robot: torch.Tensor, humans: torch.Tensor,
              mask: torch.Tensor) -> EventCounts:
        """Event counts of one inference per sample; ``n_valid + delay`` bins are processed."""
        bins = mask.sum(1).clamp(min=1).long() + self.config.delay
        return count_events(self.path(), lambda: self(robot, humans, mask), bins)

    def path(self) -> list[tuple[str, nn.Module]]:
        """The blocks of SFE then SAN, in the order events flow (for event counting)."""
        return spiking_path(self.sfe, self.san)


def spiking_path(sfe: SpikingFeatureExtractor,
                 san: SpikingActorNetwork) -> list[tuple[str, nn.Module]]:
    """``(name, block)`` of the SFE then the SAN, in the order events flow."""
    return ([(f"sfe.{i}", m) for i, m in enumerate(sfe.blocks)]
            + [(f"san.{i}", m) for i, m in enumerate(san.blocks)])


__all__ = ["SpikingActor", "SpikingActorNetwork", "SpikingFeatureExtractor", "decode_features",
           "spiking_path", "stack_agents", "valid_window", "window_mean"]
