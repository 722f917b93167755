"""The spiking blocks the networks are made of (lava-dl ``sigma_delta`` / ``cuba`` blocks).

All take and return ``(batch, features, time)``; dense weights are quantized to 8 bits
(:func:`~sinrl.snn.quantize.quantize_8bit`) in every forward pass.

* :class:`SDInput`: 8-bit quantize, then delta-encode (no weights).
* :class:`SDDense`: synapse, then a sigma-delta ReLU neuron: events in, events out.
* :class:`SDOutput`: synapse, then sigma (the accumulated linear output).
* :class:`CubaDense`: synapse, CUBA neuron, then lava-dl's one-step delay (``delay_shift``).
* :class:`CubaReadout`: synapse, then a CUBA neuron without threshold or reset (lava-dl's
  ``Affine``); returns its voltage (plus an optional output bias).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
from torch import nn

from sinrl.snn.neurons import (
    CubaNeuron,
    SigmaDeltaNeuron,
    cuba_layer,
    delta_encode,
    leaky_voltage,
    sigma,
    time_first,
    time_last,
)
from sinrl.snn.quantize import quantize_8bit, quantize_bias, quantize_decay
from sinrl.snn.windows import accumulated_mean, ordered_window_mean


class Synapse(nn.Module):
    """Dense synapse ``W_q x[t]`` for every time bin; ``weight`` is ``(out, in)``.

    ``weight_exponent`` ``e`` scales the 8-bit weights by ``2^e`` (lava-dl/Loihi's weight
    exponent): the mantissa keeps 8 bits, the step becomes ``2^e / 32``.
    """

    def __init__(self, in_features: int, out_features: int, weight_exponent: int = 0) -> None:
        super().__init__()
        self.in_features, self.out_features = in_features, out_features
        self.weight_exponent = weight_exponent
        self.weight = nn.Parameter(torch.empty(out_features, in_features))
        nn.init.kaiming_uniform_(self.weight, nonlinearity="relu")  # He init (PD)
        self.frozen: torch.Tensor | None = None  # set by :func:`frozen_weights`

    def quantized_weight(self) -> torch.Tensor:
        """The effective 8-bit weight (recomputed every call: optimizers such as fused Adam
        update parameters without bumping their version, so no cache can be trusted;
        :func:`frozen_weights` fixes it where the caller knows the weights do not change)."""
        if self.frozen is not None:
            return self.frozen
        w = quantize_8bit(self.weight)
        return w if self.weight_exponent == 0 else w * 2.0**self.weight_exponent

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # one GEMM over all (time, batch) rows; time-first storage, (B, F, T) view out
        return time_last(torch.matmul(time_first(x), self.quantized_weight().t()))


@contextmanager
def frozen_weights(module: nn.Module) -> Iterator[None]:
    """Quantize every synapse of ``module`` once, for a stretch of inference in which the
    weights do not change (a PPO rollout, an evaluation): saves the per-call quantization.
    Inside, gradients do not reach the weights."""
    synapses = [m for m in module.modules() if isinstance(m, Synapse)]
    with torch.no_grad():
        for s in synapses:
            s.frozen = s.quantized_weight()
    try:
        yield
    finally:
        for s in synapses:
            s.frozen = None


class SDInput(nn.Module):
    """Sigma-delta input block: ``delta(quantize_8bit(x))``."""

    def __init__(self, threshold: float, tau_grad: float = 1.0, scale_grad: float = 1.0,
                 quantized: bool = True) -> None:
        super().__init__()
        self.neuron = SigmaDeltaNeuron(threshold, tau_grad, scale_grad, quantized=quantized)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        n = self.neuron
        return delta_encode(quantize_8bit(x), n.threshold, n.tau_grad, n.scale_grad, n.quantized)


class SDDense(nn.Module):
    """Sigma-delta dense block: events ``(B, in, T)`` to events ``(B, out, T)``.

    ``fixed_point``: the bias on the grid of Lava's fixed-point sigma state (steps of
    ``2^-18``, :func:`~sinrl.snn.quantize.quantize_bias`), so Lava reproduces the block.
    """

    def __init__(self, in_features: int, out_features: int, threshold: float,
                 tau_grad: float = 1.0, scale_grad: float = 1.0, bias: bool = True,
                 quantized: bool = True, fixed_point: bool = False) -> None:
        super().__init__()
        self.synapse = Synapse(in_features, out_features)
        self.neuron = SigmaDeltaNeuron(threshold, tau_grad, scale_grad, quantized=quantized)
        self.bias = nn.Parameter(torch.zeros(out_features)) if bias else None
        self.fixed_point = fixed_point

    @property
    def weight(self) -> nn.Parameter:
        return self.synapse.weight

    def effective_bias(self) -> torch.Tensor | None:
        """The bias the neuron adds (on the fixed-point grid where asked)."""
        if self.bias is None or not self.fixed_point:
            return self.bias
        return quantize_bias(self.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.neuron(self.synapse(x), self.effective_bias())


class SDOutput(nn.Module):
    """Sigma output block: ``cumsum_t(W_q e) (+ bias)``, a float value per time bin."""

    def __init__(self, in_features: int, out_features: int, bias: bool = False,
                 weight_exponent: int = 0) -> None:
        super().__init__()
        self.synapse = Synapse(in_features, out_features, weight_exponent)
        self.bias = nn.Parameter(torch.zeros(out_features)) if bias else None

    @property
    def weight(self) -> nn.Parameter:
        return self.synapse.weight

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        total = sigma(self.synapse(x))
        return total if self.bias is None else time_last(time_first(total) + self.bias)

    def window_mean(self, x: torch.Tensor, window: torch.Tensor) -> torch.Tensor:
        """Mean of the output over the bins where ``window`` ``(B, T)`` is 1, ``(B, out)``:
        the block is linear, so the synapse applies once to the accumulated input mean."""
        mean = accumulated_mean(x, window) @ self.synapse.quantized_weight().t()
        return mean if self.bias is None else mean + self.bias


class CubaDense(nn.Module):
    """CUBA dense block with lava-dl's one-step output delay (``delay_shift=True``)."""

    def __init__(self, in_features: int, out_features: int, threshold: float,
                 current_decay: float, voltage_decay: float, tau_grad: float = 1.0,
                 scale_grad: float = 1.0, graded_spike: bool = False, delay_shift: bool = True,
                 quantized: bool = True) -> None:
        super().__init__()
        self.synapse = Synapse(in_features, out_features)
        self.neuron = CubaNeuron(threshold, current_decay, voltage_decay, tau_grad, scale_grad,
                                 graded_spike, quantized)
        self.delay_shift = delay_shift

    @property
    def weight(self) -> nn.Parameter:
        return self.synapse.weight

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return cuba_layer(self.synapse(x), self.neuron, self.delay_shift)


class CubaReadout(nn.Module):
    """Non-spiking leaky readout (lava-dl ``cuba.Affine``): the voltage of CUBA neurons with
    no threshold and no reset."""

    def __init__(self, in_features: int, out_features: int, current_decay: float,
                 voltage_decay: float, bias: bool = False, quantized: bool = True,
                 weight_exponent: int = 0) -> None:
        super().__init__()
        self.synapse = Synapse(in_features, out_features, weight_exponent)
        self.current_decay = quantize_decay(current_decay)
        self.voltage_decay = quantize_decay(voltage_decay)
        self.quantized = quantized
        self.bias = nn.Parameter(torch.zeros(out_features)) if bias else None

    @property
    def weight(self) -> nn.Parameter:
        return self.synapse.weight

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        v = leaky_voltage(self.synapse(x), self.current_decay, self.voltage_decay,
                          self.quantized)
        return v if self.bias is None else time_last(time_first(v) + self.bias)

    def window_mean(self, x: torch.Tensor, window: torch.Tensor) -> torch.Tensor:
        """Mean of the output over the bins where ``window`` ``(B, T)`` is 1, ``(B, out)``,
        summed in time order (the action: a deployment reproduces it bit for bit)."""
        return ordered_window_mean(self(x), window)


__all__ = ["CubaDense", "CubaReadout", "SDDense", "SDInput", "SDOutput", "Synapse",
           "frozen_weights"]
