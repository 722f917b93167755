"""The time loops of :mod:`sinrl.snn.kernels` in PyTorch, for tensors on any device.

The compiled kernels (numba) run on CPU memory only; a policy moved to a GPU runs these
instead (:mod:`sinrl.snn.neurons` picks by the tensor's device). Each function computes the
same numbers as its numba twin, operation for operation (float32 arithmetic, int64 fixed-point
states truncated toward zero), so the golden vectors hold for both
(``tests/snn/test_torch_kernels.py``). Every time bin is a few vectorized operations over all
neurons: on a GPU the loop over ``T`` (the agents and delays, ~10-20 bins) is the only
sequential part. Arrays are time-first like the numba kernels': ``(T, R, F)`` for the
sigma-delta ones, ``(T, N)`` for the integrators and the CUBA layer; the results are returned
instead of written into arguments.
"""

from __future__ import annotations

import torch

from sinrl.snn.kernels import STATE_SCALE


def _fixed(prod: torch.Tensor) -> torch.Tensor:
    """``prod / 4096`` rounded toward zero (int64)."""
    return torch.div(prod, STATE_SCALE, rounding_mode="trunc")


def _to_state(x: torch.Tensor) -> torch.Tensor:
    """``int64(4096 x)`` truncated toward zero, the product taken in float32."""
    return (x * STATE_SCALE).to(torch.int64)


def sd_forward(x: torch.Tensor, bias: torch.Tensor, theta: float, accumulate: bool,
               quantized: bool, keep_active: bool, keep_deltas: bool
               ) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
    """Sigma-delta forward of ``x`` ``(T, R, F)``: ``(events, active, deltas)`` (the last two
    ``None`` unless asked for), as :func:`sinrl.snn.kernels.sd_forward`."""
    steps = x.shape[0]
    events = torch.empty_like(x)
    active = torch.empty(x.shape, dtype=torch.uint8, device=x.device) if keep_active else None
    deltas = torch.empty_like(x) if keep_deltas else None
    total = torch.zeros_like(x[0])
    recon = torch.zeros_like(x[0])
    theta32 = torch.tensor(theta, dtype=torch.float32, device=x.device)
    for t in range(steps):
        if accumulate:
            total += x[t]
            a = (total + bias).clamp_(min=0.0)
            if active is not None:
                active[t] = a > 0.0
        else:
            a = x[t]
        d = a - recon
        if deltas is not None:
            deltas[t] = d
        y = d * (d.abs() >= theta32)
        recon += y
        events[t] = torch.floor(y * STATE_SCALE) / STATE_SCALE if quantized else y
    return events, active, deltas


def sd_backward(grad: torch.Tensor | None, active: torch.Tensor | None, accumulate: bool,
                shape: tuple[int, ...], weights: torch.Tensor | None = None,
                vec: torch.Tensor | None = None, device: torch.device | None = None
                ) -> torch.Tensor:
    """The gradient of :func:`sd_forward`'s input ``(T, R, F)`` = ``shape``, from ``grad``
    plus ``weights[t, r] * vec[r]`` (either may be ``None``), as
    :func:`sinrl.snn.kernels.sd_backward`."""
    steps = shape[0]
    out = torch.empty(shape, device=device)
    acc = torch.zeros(shape[1:], device=device)
    nxt = torch.zeros(shape[1:], device=device)
    v = None if vec is None else vec.reshape(shape[1], -1)
    for t in range(steps - 1, -1, -1):
        g = torch.zeros(shape[1:], device=device) if grad is None else grad[t]
        if weights is not None:
            g = g + weights[t, :, None] * v
        h = g - nxt
        nxt = g
        if accumulate:
            acc += h * active[t]
            out[t] = acc
        else:
            out[t] = h
    return out


def leaky_forward(x: torch.Tensor, keep: int, limit: float, quantized: bool) -> torch.Tensor:
    """lava-dl's leaky integrator on ``(T, N)``, reset where the state reaches ``limit``
    (``< 0``: none), as :func:`sinrl.snn.kernels.leaky_forward`."""
    out = torch.empty_like(x)
    reset = limit >= 0
    if quantized:
        state = torch.zeros(x.shape[1:], dtype=torch.int64, device=x.device)
        limit_q = limit * STATE_SCALE
        for t in range(x.shape[0]):
            new = _fixed(state * keep) + _to_state(x[t])
            out[t] = new.to(torch.float32) / STATE_SCALE
            state = new * ~(new.double() >= limit_q) if reset else new
        return out
    factor = torch.tensor(keep / STATE_SCALE, dtype=torch.float32)
    s = torch.zeros_like(x[0])
    for t in range(x.shape[0]):
        v = s * factor.to(x.device) + x[t]
        out[t] = v
        s = v * ~(v.double() >= limit) if reset else v
    return out


def leaky_backward(grad: torch.Tensor, keep: float) -> torch.Tensor:
    """Reverse-time filter ``gx[t] = keep gx[t+1] + g[t]`` on ``(T, N)``."""
    out = torch.empty_like(grad)
    acc = torch.zeros_like(grad[0])
    keep32 = torch.tensor(keep, dtype=torch.float32, device=grad.device)
    for t in range(grad.shape[0] - 1, -1, -1):
        acc = keep32 * acc + grad[t]
        out[t] = acc
    return out


def cuba_forward(x: torch.Tensor, keep_current: int, keep_voltage: int, limit: float,
                 quantized: bool, graded: bool, delay: bool
                 ) -> tuple[torch.Tensor, torch.Tensor]:
    """A CUBA layer on ``(T, N)``: ``(spikes, voltage before reset)``, the spikes one bin
    later when ``delay``, as :func:`sinrl.snn.kernels.cuba_forward`."""
    steps = x.shape[0]
    out = torch.empty_like(x)
    voltage = torch.empty_like(x)
    if delay:
        out[0] = 0.0
    limit32 = torch.tensor(limit, dtype=torch.float32, device=x.device)
    limit_q = limit * STATE_SCALE
    fi = torch.tensor(keep_current / STATE_SCALE, dtype=torch.float32, device=x.device)
    fv = torch.tensor(keep_voltage / STATE_SCALE, dtype=torch.float32, device=x.device)
    u = torch.zeros(x.shape[1:], dtype=torch.int64, device=x.device)
    v = torch.zeros_like(u)
    su = torch.zeros_like(x[0])
    sv = torch.zeros_like(x[0])
    for t in range(steps):
        if quantized:
            u = _fixed(u * keep_current) + _to_state(x[t])
            current = u.to(torch.float32) / STATE_SCALE
            new = _fixed(v * keep_voltage) + _to_state(current)
            volt = new.to(torch.float32) / STATE_SCALE
            v = new * ~(new.double() >= limit_q)
        else:
            su = su * fi + x[t]
            volt = sv * fv + su
            sv = volt * ~(volt.double() >= limit)
        voltage[t] = volt
        fired = volt >= limit32
        if not delay or t + 1 < steps:
            out[t + 1 if delay else t] = volt * fired if graded else fired.to(x.dtype)
    return out, voltage


def cuba_backward(grad: torch.Tensor, surrogate: torch.Tensor, keep_voltage: float,
                  keep_current: float, delay: bool) -> torch.Tensor:
    """The gradient of :func:`cuba_forward`'s input on ``(T, N)``, as
    :func:`sinrl.snn.kernels.cuba_backward`."""
    steps = grad.shape[0]
    out = torch.empty_like(grad)
    acc_v = torch.zeros_like(grad[0])
    acc_i = torch.zeros_like(grad[0])
    kv = torch.tensor(keep_voltage, dtype=torch.float32, device=grad.device)
    ki = torch.tensor(keep_current, dtype=torch.float32, device=grad.device)
    for t in range(steps - 1, -1, -1):
        if not delay or t + 1 < steps:
            g = grad[t + 1 if delay else t] * surrogate[t]
        else:
            g = torch.zeros_like(grad[0])
        acc_v = kv * acc_v + g
        acc_i = ki * acc_i + acc_v
        out[t] = acc_i
    return out
