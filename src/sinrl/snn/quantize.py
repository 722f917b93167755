"""lava-dl's fixed-point conventions, in plain PyTorch.

* 8-bit weights (``quantize_8bit``): steps of ``2/64 = 1/32``, clamped to ``[-4, 254/64]``,
  rounded half-to-even like ``torch.round``; the gradient passes straight through.
* Neuron states are integers in units of ``1/4096`` (:data:`STATE_SCALE`); thresholds are
  floored to steps of 1/64 (:data:`THRESHOLD_SCALE`); decays are ``round(4096 alpha)``.
* Sigma-delta biases on the grid of Lava's fixed-point sigma state (``quantize_bias``: steps
  of ``2^-18`` = :data:`BIAS_SCALE`), so that Lava reproduces a policy exactly
  (``docs/deploy.md``); the gradient passes straight through.
"""

from __future__ import annotations

import torch

from sinrl.snn.kernels import STATE_SCALE  # defined beside the compiled loops that use it

WEIGHT_SCALE = 64
THRESHOLD_SCALE = 64
WEIGHT_MIN, WEIGHT_MAX = -256 / WEIGHT_SCALE, 254 / WEIGHT_SCALE
#: Lava's fixed-point sigma-delta state: 1/64 (lava-dl's weight scale) x 1/4096 (its events)
BIAS_SCALE = WEIGHT_SCALE * STATE_SCALE


class _Quantize8(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        # steps of 2/64 = 1/32 (a power of two: the scalings are exact), 8-bit mantissa
        steps = WEIGHT_SCALE / 2
        return torch.round(x * steps).clamp_(WEIGHT_MIN * steps, WEIGHT_MAX * steps) \
            .mul_(1.0 / steps)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return grad


class _QuantizeBias(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return torch.round(x * BIAS_SCALE) * (1.0 / BIAS_SCALE)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return grad


class _NoGradContext:
    """Stands in for autograd's ``ctx`` when a Function's forward runs without autograd."""

    needs_input_grad = (False,) * 16

    def save_for_backward(self, *tensors: torch.Tensor) -> None:
        pass


NO_GRAD = _NoGradContext()


def run_function(fn: type[torch.autograd.Function], *args):
    """``fn.apply(*args)``, or its bare forward when autograd is off (inference is faster
    without building a graph)."""
    if torch.is_grad_enabled():
        return fn.apply(*args)
    return fn.forward(NO_GRAD, *args)


def quantize_8bit(x: torch.Tensor) -> torch.Tensor:
    """Round to steps of 1/32 and clamp to ``[-4, 254/64]``; straight-through gradient."""
    return run_function(_Quantize8, x)


def quantize_bias(x: torch.Tensor) -> torch.Tensor:
    """Round to steps of ``2^-18`` (:data:`BIAS_SCALE`); straight-through gradient."""
    return run_function(_QuantizeBias, x)


def quantize_threshold(threshold: float) -> float:
    """lava-dl's threshold: ``floor(threshold * 64) / 64``."""
    return int(threshold * THRESHOLD_SCALE) / THRESHOLD_SCALE


def quantize_decay(alpha: float) -> int:
    """A decay ``alpha`` in ``[0, 1]`` as an integer in units of ``1/4096``."""
    return int(round(alpha * STATE_SCALE))
