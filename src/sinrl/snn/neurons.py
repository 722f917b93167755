"""CUBA and sigma-delta neurons with lava-dl SLAYER semantics, in PyTorch
(``docs/decisions.md``, Spiking neurons).

lava-dl, whose conventions the paper's neuron parameters use, is archived and does not install
on Python 3.11, so the neurons are implemented here and checked against golden vectors made
with lava-dl 0.6.0 (``tests/snn/test_golden.py``). Tensors are ``(batch, features, time)``;
internally they are stored time-first, and the time loops run in compiled kernels
(:mod:`sinrl.snn.kernels`) on CPU tensors, in their PyTorch twins
(:mod:`sinrl.snn.torch_kernels`, the same numbers) on any other device.

Fixed-point forward (the default, ``quantized=True``): states are integers in units of 1/4096,
``U[t] = trunc0(U[t-1] (4096 - D_I) / 4096) + trunc(4096 x[t])``, likewise ``V`` from ``U``;
the voltage is returned before its reset. ``quantized=False`` runs the same equations in
floating point. Gradients: surrogate spike derivatives, reverse-time leaky filters through the
integrators (reset ignored), straight-through for quantization and delta encoding.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import torch
from torch import nn

from sinrl.snn import kernels, torch_kernels
from sinrl.snn.quantize import STATE_SCALE, quantize_decay, quantize_threshold, run_function

THRESHOLD_EPS = 0.01 / STATE_SCALE
_FORCE_TORCH = [False]


@contextmanager
def torch_kernels_on_cpu() -> Iterator[None]:
    """Run the PyTorch kernels on CPU tensors too (to compare them with the compiled ones)."""
    _FORCE_TORCH.append(True)
    try:
        yield
    finally:
        _FORCE_TORCH.pop()


def compiled(x: torch.Tensor) -> bool:
    """Whether ``x``'s neurons run in the compiled (numba, CPU) kernels."""
    return x.device.type == "cpu" and not _FORCE_TORCH[-1]


def time_first(x: torch.Tensor) -> torch.Tensor:
    """``(..., T)`` to a contiguous ``(T, ...)`` tensor (free when ``x`` came from
    :func:`time_last` of a contiguous tensor)."""
    return x.movedim(-1, 0).contiguous()


def time_last(x: torch.Tensor) -> torch.Tensor:
    """``(T, ...)`` back to a ``(..., T)`` view (no copy)."""
    return x.movedim(0, -1)


def _numpy(x: torch.Tensor) -> np.ndarray:
    """The numpy view of a CPU tensor (no copy)."""
    return x.detach().numpy()


def _rows(x: torch.Tensor) -> np.ndarray:
    """A ``(T, N)`` numpy view of a time-first tensor (no copy)."""
    return _numpy(x).reshape(x.shape[0], math.prod(x.shape[1:]))


def _features(x: torch.Tensor) -> np.ndarray:
    """A ``(T, R, F)`` numpy view of a time-first tensor ``(T, ..., F)`` (no copy)."""
    return _numpy(x).reshape(x.shape[0], -1, x.shape[-1])


def check_neuron_params(threshold: float, tau_grad: float, scale_grad: float,
                        **decays: float) -> None:
    """``ValueError`` unless threshold > 0, tau/scale > 0 and every decay is in [0, 1]."""
    for name, value, ok, rule in (
        ("threshold", threshold, threshold > 0, "> 0"),
        ("tau_grad", tau_grad, tau_grad > 0, "> 0"),
        ("scale_grad", scale_grad, scale_grad > 0, "> 0"),
        *((k, v, 0.0 <= v <= 1.0, "in [0, 1]") for k, v in decays.items()),
    ):
        if not (isinstance(value, int | float) and math.isfinite(value) and ok):
            raise ValueError(f"{name} must be {rule}, got {value!r}")
    if quantize_threshold(threshold) <= 0:
        raise ValueError(f"threshold must be >= 1/64 (lava-dl floors it to steps of 1/64), "
                         f"got {threshold!r}")


def _keep(decay: int) -> np.float32:
    """The fraction of a state kept per bin, ``1 - decay / 4096`` (for the backward filters)."""
    return np.float32(1.0 - decay / STATE_SCALE)


class _LeakyIntegrator(torch.autograd.Function):
    """lava-dl's fixed-point leaky integrator with optional reset at ``threshold``."""

    @staticmethod
    def forward(ctx, x, decay: int, threshold: float | None, quantized: bool):  # noqa: D102
        xt = time_first(x.float())
        limit = -1.0 if threshold is None else float(threshold)
        ctx.keep = _keep(decay)
        if not compiled(xt):
            flat = xt.reshape(xt.shape[0], -1)
            out = torch_kernels.leaky_forward(flat, STATE_SCALE - decay, limit, quantized)
            return time_last(out.reshape(xt.shape))
        out = torch.empty_like(xt)
        kernels.leaky_forward(_rows(xt), STATE_SCALE - decay, limit, quantized, _rows(out))
        return time_last(out)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        gt = time_first(grad.float())
        if not compiled(gt):
            out = torch_kernels.leaky_backward(gt.reshape(gt.shape[0], -1), float(ctx.keep))
            return time_last(out.reshape(gt.shape)), None, None, None
        out = torch.empty_like(gt)
        kernels.leaky_backward(_rows(gt), ctx.keep, _rows(out))
        return time_last(out), None, None, None


class _Spike(torch.autograd.Function):
    """Binary or graded spike with lava-dl's surrogate derivative."""

    @staticmethod
    def forward(ctx, voltage, threshold: float, tau: float, scale: float, graded: bool):  # noqa: D102
        fired = voltage >= threshold
        ctx.save_for_backward(voltage)
        ctx.params = (threshold, tau, scale, graded)
        return voltage * fired if graded else fired.to(voltage.dtype)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        (voltage,) = ctx.saved_tensors
        return grad * _surrogate(voltage, *ctx.params), None, None, None, None


def _surrogate(voltage: torch.Tensor, threshold: float, tau: float, scale: float,
               graded: bool) -> torch.Tensor:
    """lava-dl's surrogate spike derivative at ``voltage``: ``scale exp(min(v - theta, 0) /
    tau)`` (graded) or ``scale / (2 tau) exp(-|v - theta| / tau)``, in one buffer (the same
    numbers as the expression, half the time of a temporary per step)."""
    t = voltage - threshold
    if graded:
        return t.clamp_(max=0.0).div_(tau).exp_().mul_(scale)
    return t.abs_().neg_().div_(tau).exp_().mul_(scale / (2 * tau))


class CubaNeuron(nn.Module):
    """Current-based leaky integrate-and-fire neuron (lava-dl ``cuba.Neuron``).

    Args:
        threshold: firing threshold (floored to steps of 1/64); the neuron fires and resets
            where ``V >= threshold + 0.01/4096``, as lava-dl.
        current_decay, voltage_decay: ``alpha_I``, ``alpha_V`` in ``[0, 1]`` (fixed, as
            lava-dl's decay gradient is wrong by a factor of -4096).
        tau_grad, scale_grad: surrogate width ``tau = 100 tau_grad theta`` and scale
            ``0.1 scale_grad``.
        graded_spike: emit the voltage instead of 1 where the neuron fires.
        quantized: lava-dl's fixed-point forward (default) or floating point.
    """

    def __init__(self, threshold: float, current_decay: float, voltage_decay: float,
                 tau_grad: float = 1.0, scale_grad: float = 1.0, graded_spike: bool = False,
                 quantized: bool = True) -> None:
        super().__init__()
        check_neuron_params(threshold, tau_grad, scale_grad, current_decay=current_decay,
                            voltage_decay=voltage_decay)
        self.threshold = quantize_threshold(threshold)
        self.current_decay = quantize_decay(current_decay)
        self.voltage_decay = quantize_decay(voltage_decay)
        self.tau_grad, self.scale_grad = tau_grad, scale_grad
        self.graded_spike = graded_spike
        self.quantized = quantized

    def dynamics(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(current, voltage)`` of input ``x`` ``(B, F, T)``; voltage before reset."""
        current = run_function(_LeakyIntegrator, x, self.current_decay, None, self.quantized)
        voltage = run_function(_LeakyIntegrator, current, self.voltage_decay,
                                         self.threshold + THRESHOLD_EPS, self.quantized)
        return current, voltage

    def spike_params(self) -> tuple[float, float, float, bool]:
        """``(firing limit, surrogate tau, surrogate scale, graded)``: the limit is
        ``threshold + 0.01/4096``, ``tau = 100 tau_grad threshold``, scale ``0.1 scale_grad``."""
        return (self.threshold + THRESHOLD_EPS, 100.0 * self.tau_grad * self.threshold,
                0.1 * self.scale_grad, self.graded_spike)

    def spike(self, voltage: torch.Tensor) -> torch.Tensor:
        """Spikes (binary, or graded voltages) where ``voltage >= threshold + 0.01/4096``."""
        return run_function(_Spike, voltage, *self.spike_params())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.spike(self.dynamics(x)[1])


class _CubaLayer(torch.autograd.Function):
    """A CUBA neuron layer with lava-dl's output delay, in one compiled pass each way (the
    same numbers as ``CubaNeuron`` then ``delay_shift``, without five intermediates)."""

    @staticmethod
    def forward(ctx, x, neuron: CubaNeuron, delay: bool):  # noqa: D102
        xt = time_first(x.float())
        params = (STATE_SCALE - neuron.current_decay, STATE_SCALE - neuron.voltage_decay,
                  neuron.threshold + THRESHOLD_EPS, neuron.quantized, neuron.graded_spike, delay)
        if compiled(xt):
            out, voltage = torch.empty_like(xt), torch.empty_like(xt)
            kernels.split_run(kernels.cuba_forward, kernels.cuba_forward_parallel,
                              math.prod(xt.shape[1:-1]), _rows(xt), *params, _rows(out),
                              _rows(voltage))
        else:
            out, voltage = (y.reshape(xt.shape) for y in torch_kernels.cuba_forward(
                xt.reshape(xt.shape[0], -1), *params))
        ctx.save_for_backward(voltage)
        ctx.neuron, ctx.delay = neuron, delay
        return time_last(out)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        (voltage,) = ctx.saved_tensors
        n = ctx.neuron
        surrogate = _surrogate(voltage, *n.spike_params())
        gt = time_first(grad.float())
        if not compiled(gt):
            out = torch_kernels.cuba_backward(
                gt.reshape(gt.shape[0], -1), surrogate.reshape(gt.shape[0], -1),
                float(_keep(n.voltage_decay)), float(_keep(n.current_decay)), ctx.delay)
            return time_last(out.reshape(gt.shape)), None, None
        out = torch.empty_like(gt)
        args = (_rows(gt), _rows(surrogate), _keep(n.voltage_decay), _keep(n.current_decay),
                ctx.delay, _rows(out))
        kernels.split_run(kernels.cuba_backward, kernels.cuba_backward_parallel,
                          math.prod(gt.shape[1:-1]), *args)
        return time_last(out), None, None


def cuba_layer(x: torch.Tensor, neuron: CubaNeuron, delay: bool = True) -> torch.Tensor:
    """Spikes of ``neuron`` for input ``x`` ``(B, F, T)``, shifted one bin later when
    ``delay`` (lava-dl's ``delay_shift``); equal to ``neuron(x)`` then the shift."""
    return run_function(_CubaLayer, x, neuron, delay)


def leaky_voltage(x: torch.Tensor, current_decay: int, voltage_decay: int,
                  quantized: bool = True) -> torch.Tensor:
    """Voltage of a CUBA neuron without threshold or reset (lava-dl's ``Affine`` readout)."""
    current = run_function(_LeakyIntegrator, x, current_decay, None, quantized)
    return run_function(_LeakyIntegrator, current, voltage_decay, None, quantized)


class _Sigma(torch.autograd.Function):
    """Accumulation over time (``cumsum_t``) with an in-place loop on time-first storage."""

    @staticmethod
    def forward(ctx, x):  # noqa: D102
        out = time_first(x).clone()
        for t in range(1, out.shape[0]):
            out[t].add_(out[t - 1])
        return time_last(out)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        out = time_first(grad).clone()
        for t in range(out.shape[0] - 2, -1, -1):
            out[t].add_(out[t + 1])
        return time_last(out)


def sigma(x: torch.Tensor) -> torch.Tensor:
    """``cumsum`` over the last (time) axis of ``(..., T)``."""
    return run_function(_Sigma, x)


_SKIP_F32 = np.empty((0, 0, 0), np.float32)
_SKIP_U8 = np.empty((0, 0, 0), np.uint8)
_SKIP_F32_2D = np.empty((0, 0), np.float32)


def sd_events(xt: torch.Tensor, bias: torch.Tensor | None, theta: float, accumulate: bool,
              quantized: bool, keep_active: bool = True, keep_deltas: bool = False
              ) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
    """The sigma-delta forward kernel on time-first ``xt`` ``(T, ..., F)``.

    Returns ``events`` (like ``xt``), ``active`` (uint8 ReLU mask like ``xt``, or ``None``
    unless ``keep_active``) and the raw deltas (like ``xt``, or ``None`` unless
    ``keep_deltas``).
    """
    features = xt.shape[-1]
    if not compiled(xt):
        b = torch.zeros(features, device=xt.device) if bias is None else bias.detach().float()
        rows = xt.reshape(xt.shape[0], -1, features)
        events, active, deltas = torch_kernels.sd_forward(rows, b, theta, accumulate, quantized,
                                                          keep_active, keep_deltas)
        return tuple(None if y is None else y.reshape(xt.shape)
                     for y in (events, active, deltas))
    b = (np.zeros(features, np.float32) if bias is None
         else bias.detach().numpy().astype(np.float32, copy=False))
    events = torch.empty_like(xt)
    active = torch.empty(xt.shape, dtype=torch.uint8) if keep_active else None
    deltas = torch.empty_like(xt) if keep_deltas else None
    args = (_features(xt), b, np.float32(theta), accumulate, quantized, _features(events),
            _SKIP_U8 if active is None else _features(active),
            _SKIP_F32 if deltas is None else _features(deltas))
    kernels.split_run(kernels.sd_forward, kernels.sd_forward_parallel, args[0].shape[1], *args)
    return events, active, deltas


def sd_grad(grad: torch.Tensor | None, active: torch.Tensor | None, accumulate: bool,
            weights: torch.Tensor | None = None, vec: torch.Tensor | None = None,
            shape: tuple[int, ...] | None = None) -> torch.Tensor:
    """The sigma-delta backward kernel: the gradient of the input, time-first like
    ``grad`` ``(T, ..., F)``. A decoder's gradient ``weights[t, r] * vec[r]`` (``weights``
    ``(T, R)``, ``vec`` ``(R, F)``) adds to ``grad`` (which may then be ``None``: give
    ``shape``) without being spelled out as a ``(T, R, F)`` array."""
    shape = tuple(grad.shape if grad is not None else shape)
    probe = grad if grad is not None else weights
    if probe is not None and not compiled(probe):
        rows = (shape[0], math.prod(shape[1:-1]), shape[-1])
        out = torch_kernels.sd_backward(
            None if grad is None else grad.reshape(rows),
            active.reshape(rows) if accumulate else None, accumulate, rows,
            None if weights is None else weights, vec, probe.device)
        return out.reshape(shape)
    out = torch.empty(shape)
    mask = _features(active) if accumulate else _SKIP_U8
    w = _SKIP_F32_2D if weights is None else _numpy(weights)
    v = _SKIP_F32_2D if vec is None else _numpy(vec).reshape(w.shape[1], -1)
    args = (_SKIP_F32 if grad is None else _features(grad), mask, accumulate, _features(out),
            w, v)
    kernels.split_run(kernels.sd_backward, kernels.sd_backward_parallel,
                      _features(out).shape[1], *args)
    return out


class _SigmaDelta(torch.autograd.Function):
    """``delta(relu(cumsum_t(x) + bias))`` (or ``delta(x)``) in one compiled pass."""

    @staticmethod
    def forward(ctx, x, bias, threshold, tau_grad: float, scale_grad: float,  # noqa: D102
                accumulate: bool, quantized: bool):
        theta = float(threshold)
        learn = ctx.needs_input_grad[2]
        backward = accumulate and any(ctx.needs_input_grad[:3])
        events, active, deltas = sd_events(time_first(x.float()), bias, theta, accumulate,
                                           quantized, keep_active=backward, keep_deltas=learn)
        ctx.save_for_backward(active, deltas)
        ctx.params = (theta, tau_grad, scale_grad, accumulate, learn, bias is not None)
        return time_last(events)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        active, deltas = ctx.saved_tensors
        theta, tau_grad, scale_grad, accumulate, learn, has_bias = ctx.params
        gt = time_first(grad.float())
        grad_x = sd_grad(gt, active, accumulate)
        # d bias = sum over time and batch of the pre-sigma gradient = grad_x at t = 0
        grad_bias = grad_x[0].reshape(-1, gt.shape[-1]).sum(0) if has_bias else None
        grad_theta = None
        if learn:
            above = deltas.abs() > theta
            surrogate = -deltas * scale_grad * torch.exp(-(deltas.abs() - theta) / tau_grad)
            local = torch.where(above, surrogate / theta, -torch.sign(deltas))
            grad_theta = (gt * local).sum().reshape(1)
        return time_last(grad_x), grad_bias, grad_theta, None, None, None, None


def _threshold_tensor(threshold: float | torch.Tensor) -> torch.Tensor:
    return threshold if torch.is_tensor(threshold) else torch.tensor([float(threshold)])


def delta_encode(a: torch.Tensor, threshold: float | torch.Tensor, tau_grad: float = 1.0,
                 scale_grad: float = 1.0, quantized: bool = True) -> torch.Tensor:
    """Sigma-delta events of ``a`` ``(B, F, T)`` (lava-dl ``Delta``, residual kept).

    ``d = a[t] - a[t-1] + r``; event ``y = d`` where ``|d| >= theta`` else 0; ``r = d - y``;
    events floored to steps of 1/4096 in the quantized mode. Backward is straight-through
    (``g[t] - g[t+1]``); a learnable ``threshold`` tensor gets lava-dl's threshold gradient.
    """
    return run_function(_SigmaDelta, a, None, _threshold_tensor(threshold), tau_grad, scale_grad,
                             False, quantized)


class SigmaDeltaNeuron(nn.Module):
    """Sigma-delta ReLU neuron (lava-dl ``sigma_delta.Neuron``).

    ``forward(x)`` returns the delta events of ``relu(cumsum_t(x) + bias)``.

    Args:
        threshold: delta threshold (floored to steps of 1/64).
        tau_grad, scale_grad: shape the gradient of a learnable threshold only.
        learn_threshold: make the threshold a parameter.
        quantized: floor events to steps of 1/4096 (lava-dl) or keep them in float.
    """

    def __init__(self, threshold: float, tau_grad: float = 1.0, scale_grad: float = 1.0,
                 learn_threshold: bool = False, quantized: bool = True) -> None:
        super().__init__()
        check_neuron_params(threshold, tau_grad, scale_grad)
        value = torch.tensor([quantize_threshold(threshold)])
        if learn_threshold:
            self.threshold = nn.Parameter(value)
        else:
            self.register_buffer("threshold", value)
        self.tau_grad, self.scale_grad = tau_grad, scale_grad
        self.quantized = quantized

    def forward(self, x: torch.Tensor, bias: torch.Tensor | None = None) -> torch.Tensor:
        return run_function(_SigmaDelta, x, bias, self.threshold, self.tau_grad,
                            self.scale_grad, True, self.quantized)
