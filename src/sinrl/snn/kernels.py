"""Compiled time loops of the spiking neurons (numba, CPU).

The neurons are sequential in time, so in PyTorch each time bin costs several small kernel
launches; here one compiled pass per layer walks every ``(neuron, time)`` pair. Arrays are
time-first ``(T, N)`` float32 (``N`` = batch × features), as stored by
:mod:`sinrl.snn.neurons`. Each function mirrors one formula of SPEC §5.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

STATE_SCALE = 4096


@njit(cache=True, parallel=True)
def sd_forward(x, bias, theta, accumulate, rectify, quantized, events, active, deltas):
    """Sigma-delta forward.

    ``a[t] = relu(cumsum(x)[t] + bias)`` (or ``x[t]`` without ``accumulate``/``rectify``),
    ``d = a[t] - (events so far)``, ``y = d`` where ``|d| >= theta`` else 0, events floored to
    1/4096 when ``quantized``. ``active`` (T, N) records ``relu' = 1``; ``deltas`` (T, N) the
    values ``d`` when it has ``T`` rows (learnable threshold), else it is ignored.
    ``bias`` is ``(F,)`` with ``N = B * F`` (features fastest).
    """
    steps, n = x.shape
    n_feat = bias.shape[0]
    keep_deltas = deltas.shape[0] == steps
    zero = np.float32(0.0)
    for i in prange(n):
        b = bias[i % n_feat]
        total = zero
        recon = zero
        for t in range(steps):
            if accumulate:
                total += x[t, i]
                a = total + b
            else:
                a = x[t, i]
            if rectify:
                on = a > 0.0
                active[t, i] = on
                if not on:
                    a = zero
            d = a - recon
            if keep_deltas:
                deltas[t, i] = d
            y = d if abs(d) >= theta else zero
            recon += y
            events[t, i] = math.floor(y * STATE_SCALE) / STATE_SCALE if quantized else y


@njit(cache=True, parallel=True)
def sd_backward(grad, active, accumulate, rectify, grad_x):
    """Straight-through delta (``g[t] - g[t+1]``), ReLU mask, then reverse cumsum for sigma."""
    steps, n = grad.shape
    zero = np.float32(0.0)
    for i in prange(n):
        acc = zero
        for t in range(steps - 1, -1, -1):
            h = grad[t, i] - (grad[t + 1, i] if t + 1 < steps else zero)
            if rectify and not active[t, i]:
                h = zero
            if accumulate:
                acc += h
                grad_x[t, i] = acc
            else:
                grad_x[t, i] = h


@njit(cache=True, parallel=True)
def leaky_forward(x, keep, limit, quantized, out):
    """lava-dl's leaky integrator with reset where the state reaches ``limit`` (``< 0``: no
    reset). Quantized: integer states in 1/4096, ``trunc0(s keep / 4096) + trunc(4096 x)``."""
    steps, n = x.shape
    factor = np.float32(keep / STATE_SCALE)
    for i in prange(n):
        if quantized:
            state = np.int64(0)
            for t in range(steps):
                prod = state * keep
                shifted = prod // STATE_SCALE if prod >= 0 else -((-prod) // STATE_SCALE)
                new = shifted + np.int64(np.float32(x[t, i] * np.float32(STATE_SCALE)))
                out[t, i] = np.float32(new) / np.float32(STATE_SCALE)
                state = 0 if (limit >= 0 and new >= limit * STATE_SCALE) else new
        else:
            s = np.float32(0.0)
            for t in range(steps):
                s = s * factor + x[t, i]
                out[t, i] = s
                if limit >= 0 and s >= limit:
                    s = np.float32(0.0)


@njit(cache=True, parallel=True)
def leaky_backward(grad, keep, grad_x):
    """Reverse-time filter ``gx[t] = keep * gx[t+1] + g[t]`` (reset ignored, as lava-dl)."""
    steps, n = grad.shape
    for i in prange(n):
        acc = np.float32(0.0)
        for t in range(steps - 1, -1, -1):
            acc = keep * acc + grad[t, i]
            grad_x[t, i] = acc
