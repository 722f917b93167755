"""Compiled time loops of the spiking neurons (numba, CPU).

The neurons are sequential in time, so in PyTorch each time bin costs several small kernel
launches; here one compiled pass per layer walks every ``(time, neuron)`` pair. Arrays are
time-first ``(T, N)`` float32 (``N`` = batch × features, features fastest), as stored by
:mod:`sinrl.snn.neurons`. Work is split into chunks of contiguous neurons; inside a chunk the
time loop is outer and the neuron loop inner, so memory is read row by row. Each function
mirrors one formula of SPEC §5.
"""

from __future__ import annotations

import types

import numpy as np
from numba import njit, prange

STATE_SCALE = 4096
CHUNK = 2048
#: below this many ``(T, N)`` elements a kernel runs on one thread (waking threads costs more)
PARALLEL_MIN = 200_000


def sd_forward(x, bias, theta, accumulate, quantized, events, active, deltas):
    """Sigma-delta forward.

    ``a[t] = relu(cumsum(x)[t] + bias)`` (or ``x[t]`` without ``accumulate``),
    ``d = a[t] - (events so far)``, ``y = d`` where ``|d| >= theta`` else 0, events floored to
    1/4096 when ``quantized``. ``active`` (T, N) records ``relu' = 1``; ``deltas`` (T, N) the
    values ``d`` when it has ``T`` rows (learnable threshold), else it is ignored.
    ``bias`` is ``(F,)`` with ``N = B * F``.
    """
    steps, n = x.shape
    n_feat = bias.shape[0]
    rows = n // n_feat
    per_chunk = max(1, CHUNK // n_feat)
    keep_deltas = deltas.shape[0] == steps
    zero = np.float32(0.0)
    scale = np.float32(STATE_SCALE)
    inv = np.float32(1.0 / STATE_SCALE)
    for c in prange((rows + per_chunk - 1) // per_chunk):
        r_lo, r_hi = c * per_chunk, min((c + 1) * per_chunk, rows)
        lo, hi = r_lo * n_feat, r_hi * n_feat
        total = np.zeros(hi - lo, np.float32)
        recon = np.zeros(hi - lo, np.float32)
        for t in range(steps):
            for r in range(r_lo, r_hi):
                base = r * n_feat
                for f in range(n_feat):
                    i = base + f
                    k = i - lo
                    if accumulate:
                        total[k] += x[t, i]
                        a = total[k] + bias[f]
                        active[t, i] = a > zero
                        a = a if a > zero else zero
                    else:
                        a = x[t, i]
                    d = a - recon[k]
                    if keep_deltas:
                        deltas[t, i] = d
                    y = d if abs(d) >= theta else zero
                    recon[k] += y
                    events[t, i] = np.floor(y * scale) * inv if quantized else y


def sd_backward(grad, active, accumulate, grad_x):
    """Straight-through delta (``g[t] - g[t+1]``), ReLU mask, then reverse cumsum for sigma."""
    steps, n = grad.shape
    zero = np.float32(0.0)
    for c in prange((n + CHUNK - 1) // CHUNK):
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n)
        acc = np.zeros(hi - lo, np.float32)
        for t in range(steps - 1, -1, -1):
            for i in range(lo, hi):
                h = grad[t, i] - (grad[t + 1, i] if t + 1 < steps else zero)
                if accumulate:
                    if not active[t, i]:
                        h = zero
                    acc[i - lo] += h
                    grad_x[t, i] = acc[i - lo]
                else:
                    grad_x[t, i] = h


def leaky_forward(x, keep, limit, quantized, out):
    """lava-dl's leaky integrator with reset where the state reaches ``limit`` (``< 0``: no
    reset). Quantized: integer states in 1/4096, ``trunc0(s keep / 4096) + trunc(4096 x)``."""
    steps, n = x.shape
    factor = np.float32(keep / STATE_SCALE)
    scale = np.float32(STATE_SCALE)
    limit_q = limit * STATE_SCALE
    for c in prange((n + CHUNK - 1) // CHUNK):
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n)
        state = np.zeros(hi - lo, np.int64)
        s = np.zeros(hi - lo, np.float32)
        for t in range(steps):
            for i in range(lo, hi):
                k = i - lo
                if quantized:
                    prod = state[k] * keep
                    shifted = prod // STATE_SCALE if prod >= 0 else -((-prod) // STATE_SCALE)
                    new = shifted + np.int64(x[t, i] * scale)
                    out[t, i] = np.float32(new) / scale
                    state[k] = 0 if (limit >= 0 and new >= limit_q) else new
                else:
                    v = s[k] * factor + x[t, i]
                    out[t, i] = v
                    s[k] = 0 if (limit >= 0 and v >= limit) else v


def leaky_backward(grad, keep, grad_x):
    """Reverse-time filter ``gx[t] = keep * gx[t+1] + g[t]`` (reset ignored, as lava-dl)."""
    steps, n = grad.shape
    for c in prange((n + CHUNK - 1) // CHUNK):
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n)
        acc = np.zeros(hi - lo, np.float32)
        for t in range(steps - 1, -1, -1):
            for i in range(lo, hi):
                acc[i - lo] = keep * acc[i - lo] + grad[t, i]
                grad_x[t, i] = acc[i - lo]


def _compile(fn):
    """``fn`` compiled twice, serial and parallel; the call picks by the array size.

    The parallel twin is a copy of ``fn`` under another name: numba's on-disk cache is keyed
    by the function's name, and the two builds would otherwise overwrite each other.
    """
    serial = njit(cache=True)(fn)
    twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_parallel")
    twin.__qualname__ = fn.__qualname__ + "_parallel"
    parallel = njit(cache=True, parallel=True)(twin)

    def call(first, *args):
        return (parallel if first.size >= PARALLEL_MIN else serial)(first, *args)

    call.__doc__ = fn.__doc__
    call.__name__ = fn.__name__
    return call


sd_forward = _compile(sd_forward)
sd_backward = _compile(sd_backward)
leaky_forward = _compile(leaky_forward)
leaky_backward = _compile(leaky_backward)
