"""Compiled time loops of the spiking neurons (numba, CPU).

The neurons are sequential in time, so in PyTorch each time bin costs several small kernel
launches; here one compiled pass per layer walks every ``(time, neuron)`` pair. Arrays are
time-first, as stored by :mod:`sinrl.snn.neurons`: ``(T, R, F)`` (batch rows, features) for
the sigma-delta kernels, ``(T, N)`` (``N`` = batch × features) for the leaky integrators and
the fused CUBA layer. Each kernel that the PPO update's batches use has a ``*_parallel`` twin
over numba's threads; :func:`split_run` picks one. The
inner loops run over contiguous neurons without branches, so LLVM vectorizes them (about 6×
faster than the branching version). Each function mirrors one formula of the neurons
(``docs/decisions.md``, Spiking neurons).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit

STATE_SCALE = 4096
SHIFT = 12  # log2(STATE_SCALE)
CHUNK = 4096


def _sd_forward_rows(x, bias, theta, accumulate, quantized, events, active, deltas, lo, hi):
    """Sigma-delta forward of batch rows ``[lo, hi)`` (see :func:`sd_forward`)."""
    steps, _, n = x.shape
    keep_active = active.shape[0] == steps
    keep_deltas = deltas.shape[0] == steps
    zero = np.float32(0.0)
    scale = np.float32(STATE_SCALE)
    inv = np.float32(1.0 / STATE_SCALE)
    total = np.zeros(n, np.float32)
    recon = np.zeros(n, np.float32)
    for r in range(lo, hi):
        total[:] = zero
        recon[:] = zero
        for t in range(steps):
            xt, et = x[t, r], events[t, r]
            for k in range(n):
                if accumulate:
                    total[k] += xt[k]
                    a = max(total[k] + bias[k], zero)
                    if keep_active:
                        active[t, r, k] = np.uint8(a > zero)
                else:
                    a = xt[k]
                d = a - recon[k]
                if keep_deltas:
                    deltas[t, r, k] = d
                y = d * np.float32(abs(d) >= theta)
                recon[k] += y
                et[k] = np.floor(y * scale) * inv if quantized else y


def sd_forward(x, bias, theta, accumulate, quantized, events, active, deltas):
    """Sigma-delta forward on ``(T, R, F)`` arrays (time, batch rows, features).

    ``a[t] = relu(cumsum(x)[t] + bias)`` (or ``x[t]`` without ``accumulate``),
    ``d = a[t] - (events so far)``, ``y = d`` where ``|d| >= theta`` else 0, events floored to
    1/4096 when ``quantized``. ``bias`` is ``(F,)``. ``active`` (uint8) records ``relu' = 1``
    and ``deltas`` the values ``d`` (learnable threshold) when they have ``T`` rows; pass
    ``(0, 0, 0)`` arrays to skip them. One batch row at a time: its state (``F`` values)
    stays in L1 while the row walks through time.
    """
    _sd_forward_rows(x, bias, theta, accumulate, quantized, events, active, deltas, 0,
                     x.shape[1])


def sd_forward_parallel(x, bias, theta, accumulate, quantized, events, active, deltas, parts):
    """:func:`sd_forward` with the batch rows split in ``parts`` over numba's threads."""
    rows = x.shape[1]
    per = (rows + parts - 1) // parts
    for c in numba.prange(parts):
        _sd_forward_rows(x, bias, theta, accumulate, quantized, events, active, deltas,
                         c * per, min(rows, (c + 1) * per))


def _sd_backward_bin(gt, w, vr, nxt, acc, active, accumulate, out):
    """One bin of :func:`_sd_backward_rows`; its incoming gradient is ``gt + w * vr``."""
    for k in range(out.shape[0]):
        g = gt[k] + w * vr[k]
        h = g - nxt[k]
        nxt[k] = g
        if accumulate:
            acc[k] += h * np.float32(active[k])
            out[k] = acc[k]
        else:
            out[k] = h


def _sd_backward_rows(grad, active, accumulate, grad_x, lo, hi, weights, vec):
    """Sigma-delta backward of batch rows ``[lo, hi)`` (see :func:`sd_backward`)."""
    steps, _, n = grad_x.shape
    has_grad = grad.shape[0] == steps
    has_vec = weights.shape[0] == steps
    zero = np.float32(0.0)
    acc = np.zeros(n, np.float32)
    nxt = np.zeros(n, np.float32)
    zeros = np.zeros(n, np.float32)  # stands in for a missing part of the gradient
    no_mask = np.zeros(n, np.uint8)  # without accumulation there is no ReLU mask
    for r in range(lo, hi):
        acc[:] = zero
        nxt[:] = zero
        vr = vec[r] if has_vec else zeros
        for t in range(steps - 1, -1, -1):
            _sd_backward_bin(grad[t, r] if has_grad else zeros,
                             weights[t, r] if has_vec else zero, vr, nxt, acc,
                             active[t, r] if accumulate else no_mask, accumulate,
                             grad_x[t, r])


def sd_backward(grad, active, accumulate, grad_x, weights, vec):
    """Straight-through delta (``g[t] - g[t+1]``), ReLU mask, then reverse cumsum for sigma;
    ``(T, R, F)`` arrays, one batch row at a time. The incoming gradient is
    ``g = grad + weights[t, r] * vec[r]``: ``weights`` ``(T, R)`` and ``vec`` ``(R, F)`` carry
    a decoder's gradient (an average over time bins) without a ``(T, R, F)`` array for it;
    pass ``(0, 0, 0)`` for ``grad`` or ``(0, 0)`` for ``weights`` to leave a part out."""
    _sd_backward_rows(grad, active, accumulate, grad_x, 0, grad_x.shape[1], weights, vec)


def sd_backward_parallel(grad, active, accumulate, grad_x, weights, vec, parts):
    """:func:`sd_backward` with the batch rows split in ``parts`` over numba's threads."""
    rows = grad_x.shape[1]
    per = (rows + parts - 1) // parts
    for c in numba.prange(parts):
        _sd_backward_rows(grad, active, accumulate, grad_x, c * per,
                          min(rows, (c + 1) * per), weights, vec)


def leaky_forward(x, keep, limit, quantized, out):
    """lava-dl's leaky integrator with reset where the state reaches ``limit`` (``< 0``: no
    reset). Quantized: integer states in 1/4096, ``trunc0(s keep / 4096) + trunc(4096 x)``."""
    steps, n = x.shape
    factor = np.float32(keep / STATE_SCALE)
    scale = np.float32(STATE_SCALE)
    reset = limit >= 0
    limit_q = limit * STATE_SCALE
    for c in range((n + CHUNK - 1) // CHUNK):
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n)
        state = np.zeros(hi - lo, np.int64)
        s = np.zeros(hi - lo, np.float32)
        for t in range(steps):
            xt, ot = x[t, lo:hi], out[t, lo:hi]
            for k in range(hi - lo):
                if quantized:
                    prod = state[k] * keep
                    # division by 4096 rounding toward zero, with shifts
                    shifted = (prod + ((prod >> 63) & (STATE_SCALE - 1))) >> SHIFT
                    new = shifted + np.int64(xt[k] * scale)
                    ot[k] = np.float32(new) / scale
                    state[k] = new * np.int64(not (reset and new >= limit_q))
                else:
                    v = s[k] * factor + xt[k]
                    ot[k] = v
                    s[k] = v * np.float32(not (reset and v >= limit))


def leaky_backward(grad, keep, grad_x):
    """Reverse-time filter ``gx[t] = keep * gx[t+1] + g[t]`` (reset ignored, as lava-dl)."""
    steps, n = grad.shape
    for c in range((n + CHUNK - 1) // CHUNK):
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n)
        acc = np.zeros(hi - lo, np.float32)
        for t in range(steps - 1, -1, -1):
            gt, out = grad[t, lo:hi], grad_x[t, lo:hi]
            for k in range(hi - lo):
                acc[k] = keep * acc[k] + gt[k]
                out[k] = acc[k]


def _cuba_forward_cols(x, keep_current, keep_voltage, limit, quantized, graded, delay, out,
                       voltage, lo, hi):
    """:func:`cuba_forward` of the neurons (columns) ``[lo, hi)``, ``CHUNK`` at a time."""
    steps = x.shape[0]
    scale = np.float32(STATE_SCALE)
    fi = np.float32(keep_current / STATE_SCALE)
    fv = np.float32(keep_voltage / STATE_SCALE)
    limit_q = limit * STATE_SCALE
    limit32 = np.float32(limit)
    one = np.float32(1.0)
    if delay:
        out[0, lo:hi] = np.float32(0.0)
    for c_lo in range(lo, hi, CHUNK):
        c_hi = min(c_lo + CHUNK, hi)
        u = np.zeros(c_hi - c_lo, np.int64)
        v = np.zeros(c_hi - c_lo, np.int64)
        su = np.zeros(c_hi - c_lo, np.float32)
        sv = np.zeros(c_hi - c_lo, np.float32)
        for t in range(steps):
            xt, vt = x[t, c_lo:c_hi], voltage[t, c_lo:c_hi]
            ot = out[min(t + 1, steps - 1) if delay else t, c_lo:c_hi]
            write = not delay or t + 1 < steps
            for k in range(c_hi - c_lo):
                if quantized:
                    prod = u[k] * keep_current
                    u[k] = ((prod + ((prod >> 63) & (STATE_SCALE - 1))) >> SHIFT) \
                        + np.int64(xt[k] * scale)
                    current = np.float32(u[k]) / scale
                    prod = v[k] * keep_voltage
                    new = ((prod + ((prod >> 63) & (STATE_SCALE - 1))) >> SHIFT) \
                        + np.int64(current * scale)
                    volt = np.float32(new) / scale
                    v[k] = new * np.int64(not new >= limit_q)
                else:
                    su[k] = su[k] * fi + xt[k]
                    volt = sv[k] * fv + su[k]
                    sv[k] = volt * np.float32(not volt >= limit)
                vt[k] = volt
                fired = np.float32(volt >= limit32)
                if write:
                    ot[k] = (volt if graded else one) * fired


def cuba_forward(x, keep_current, keep_voltage, limit, quantized, graded, delay, out, voltage):
    """A CUBA layer's neurons in one pass on ``(T, N)`` arrays: current and voltage
    integrators (the voltage reset where it reaches ``limit``), spikes (1, or the voltage if
    ``graded``) where the voltage reaches ``float32(limit)``, and lava-dl's one-bin output
    delay when ``delay`` (``out[0] = 0``, ``out[t + 1] = spike[t]``). ``voltage`` gets the
    voltage before reset. Bit for bit the chain ``leaky_forward`` -> ``leaky_forward`` ->
    spike -> delay."""
    _cuba_forward_cols(x, keep_current, keep_voltage, limit, quantized, graded, delay, out,
                       voltage, 0, x.shape[1])


def cuba_forward_parallel(x, keep_current, keep_voltage, limit, quantized, graded, delay, out,
                          voltage, parts):
    """:func:`cuba_forward` with the neurons split in ``parts`` over numba's threads."""
    n = x.shape[1]
    per = (n + parts - 1) // parts
    for p in numba.prange(parts):
        _cuba_forward_cols(x, keep_current, keep_voltage, limit, quantized, graded, delay, out,
                           voltage, p * per, min(n, (p + 1) * per))


def _cuba_backward_cols(grad, surrogate, keep_voltage, keep_current, delay, grad_x, lo, hi):
    """:func:`cuba_backward` of the columns ``[lo, hi)``, ``CHUNK`` at a time."""
    steps = grad.shape[0]
    zero = np.float32(0.0)
    for c_lo in range(lo, hi, CHUNK):
        c_hi = min(c_lo + CHUNK, hi)
        acc_v = np.zeros(c_hi - c_lo, np.float32)
        acc_i = np.zeros(c_hi - c_lo, np.float32)
        for t in range(steps - 1, -1, -1):
            read = not delay or t + 1 < steps
            gt = grad[min(t + 1, steps - 1) if delay else t, c_lo:c_hi]
            st, out = surrogate[t, c_lo:c_hi], grad_x[t, c_lo:c_hi]
            for k in range(c_hi - c_lo):
                g = gt[k] * st[k] if read else zero
                acc_v[k] = keep_voltage * acc_v[k] + g
                acc_i[k] = keep_current * acc_i[k] + acc_v[k]
                out[k] = acc_i[k]


def cuba_backward(grad, surrogate, keep_voltage, keep_current, delay, grad_x):
    """The gradient of :func:`cuba_forward`'s input: the delay, the surrogate spike
    derivative ``surrogate`` ``(T, N)``, then the voltage and current filters in reverse
    time (reset ignored, as lava-dl), ``keep_*`` in ``[0, 1]``."""
    _cuba_backward_cols(grad, surrogate, keep_voltage, keep_current, delay, grad_x, 0,
                        grad.shape[1])


def cuba_backward_parallel(grad, surrogate, keep_voltage, keep_current, delay, grad_x, parts):
    """:func:`cuba_backward` with the neurons split in ``parts`` over numba's threads."""
    n = grad.shape[1]
    per = (n + parts - 1) // parts
    for p in numba.prange(parts):
        _cuba_backward_cols(grad, surrogate, keep_voltage, keep_current, delay, grad_x,
                            p * per, min(n, (p + 1) * per))


_OPTIONS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_sd_forward_rows = njit(inline="always", **_OPTIONS)(_sd_forward_rows)
_sd_backward_bin = njit(inline="always", **_OPTIONS)(_sd_backward_bin)
_sd_backward_rows = njit(inline="always", **_OPTIONS)(_sd_backward_rows)
_cuba_forward_cols = njit(inline="always", **_OPTIONS)(_cuba_forward_cols)
_cuba_backward_cols = njit(inline="always", **_OPTIONS)(_cuba_backward_cols)
leaky_forward = njit(**_OPTIONS)(leaky_forward)
leaky_backward = njit(**_OPTIONS)(leaky_backward)
# one thread for small batches (rollouts, evaluation: waking the pool costs more than the
# pass); the PPO update's batches (256 samples x 128 neurons) split over the cores, which
# saves ~7 % of an SD and ~12 % of a CUBA update on 2 cores (in-process A/B)
sd_forward = njit(**_OPTIONS)(sd_forward)
sd_backward = njit(**_OPTIONS)(sd_backward)
cuba_forward = njit(**_OPTIONS)(cuba_forward)
cuba_backward = njit(**_OPTIONS)(cuba_backward)
sd_forward_parallel = njit(parallel=True, **_OPTIONS)(sd_forward_parallel)
sd_backward_parallel = njit(parallel=True, **_OPTIONS)(sd_backward_parallel)
cuba_forward_parallel = njit(parallel=True, **_OPTIONS)(cuba_forward_parallel)
cuba_backward_parallel = njit(parallel=True, **_OPTIONS)(cuba_backward_parallel)

#: batch rows (samples) from which the parallel kernels pay
PARALLEL_ROWS = 64


def split_run(serial, parallel, rows: int, *args) -> None:
    """``serial(*args)``, or ``parallel(*args, parts)`` over numba's threads once ``rows``
    batch rows (samples) make it pay."""
    parts = numba.get_num_threads() if rows >= PARALLEL_ROWS else 1
    if parts > 1:
        parallel(*args, parts)
    else:
        serial(*args)
