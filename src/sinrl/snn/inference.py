"""Lean inference of the sigma-delta path: SFE -> SAN (action mean) and the critic's decoded
SFE features, without autograd or modules.

Training runs the torch blocks (autograd, exact PPO re-evaluation). A rollout or evaluation
step only needs the forward pass at a small batch, where the blocks' per-operation cost (~5 µs
for each of ~120 torch operations) is several times the arithmetic. Here the input encoding,
the neurons (the kernels of :mod:`sinrl.snn.kernels`), the decoders and the readout are a few
compiled calls, and each synapse is one matrix product (torch/MKL). The events equal the
blocks' exactly (the same kernels on the same sums: products of 8-bit weights and events in
steps of 1/4096 are exact in float32, as is every partial sum below 128 in magnitude, in any
order); the decoded means agree to float rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from numba import njit

from sinrl.snn import kernels
from sinrl.snn.blocks import SDDense, SDInput, SDOutput
from sinrl.snn.quantize import WEIGHT_MAX, WEIGHT_MIN, WEIGHT_SCALE

_OPTIONS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_STEPS = np.float32(WEIGHT_SCALE / 2)  # 8-bit input quantization: steps of 1/32


@njit(**_OPTIONS)
def _encode_input(robot, humans, mask, bins):
    """``(T, B, 6 + F)`` stacked, masked and 8-bit quantized input bins (``stack_agents``
    then ``quantize_8bit``)."""
    b, _, f = humans.shape
    r = robot.shape[1]
    x = np.zeros((bins, b, r + f), np.float32)
    lo, hi = np.float32(WEIGHT_MIN * _STEPS), np.float32(WEIGHT_MAX * _STEPS)
    inv = np.float32(1.0) / _STEPS
    for i in range(b):
        for t in range(min(bins, humans.shape[1])):
            m = mask[i, t]
            seen = np.float32(1.0) if t == 0 else m  # bin 0 carries the robot alone too
            for k in range(r + f):
                v = robot[i, k] * seen if k < r else humans[i, t, k - r] * m
                x[t, i, k] = min(max(np.rint(v * _STEPS), lo), hi) * inv
    return x


@njit(**_OPTIONS)
def _accumulated_mean(events, n_valid):
    """``(B, F)`` mean over bins ``[0, n_valid)`` of the accumulated events (the decoder)."""
    steps, b, f = events.shape
    out = np.zeros((b, f), np.float32)
    for i in range(b):
        n = max(n_valid[i], 1)
        for t in range(min(n, steps)):
            w = np.float32(n - t) / np.float32(n)
            for k in range(f):
                out[i, k] += w * events[t, i, k]
    return out


@njit(**_OPTIONS)
def _input_events(robot, humans, mask):
    """The quantized input bins ``(T, B, 6 + F)`` (``T`` = the most humans present, >= 1)
    and the valid humans per sample ``(B,)``."""
    b = robot.shape[0]
    n_valid = np.zeros(b, np.int64)
    for i in range(b):
        n_valid[i] = int(mask[i].sum())
    bins = max(n_valid.max(), 1) if b else 1
    x = _encode_input(robot, humans, mask, bins)
    return x, n_valid


@njit(**_OPTIONS)
def _neuron(z, bias, theta, accumulate, quantized):
    """SD events of ``z`` ``(T, B, F)`` (no ReLU mask, no deltas)."""
    events = np.empty_like(z)
    kernels.sd_forward(z, bias, theta, accumulate, quantized, events,
                       np.empty((0, 0, 0), np.uint8), np.empty((0, 0, 0), np.float32))
    return events


@njit(**_OPTIONS)
def _readout(events, n_valid, weight_t, bias):
    """The sigma readout's window mean ``(B, out)``: accumulated mean ``(B, in)`` (returned
    too), then the synapse."""
    hidden = _accumulated_mean(events, n_valid)
    b, n_in = hidden.shape
    mean = np.empty((b, weight_t.shape[1]), np.float32)
    for i in range(b):
        for j in range(weight_t.shape[1]):
            acc = np.float32(0.0)
            for k in range(n_in):
                acc += hidden[i, k] * weight_t[k, j]
            mean[i, j] = acc + bias[j]
    return mean, hidden


def sd_layout(sfe: list, san: list) -> bool:
    """Whether SFE blocks ``SDInput, SDDense...`` and SAN blocks ``SDDense..., SDOutput``
    (every dense block with a bias) are what :class:`SDInference` runs."""
    if not sfe or not san or not isinstance(sfe[0], SDInput) \
            or not isinstance(san[-1], SDOutput):
        return False
    return all(isinstance(d, SDDense) and d.bias is not None for d in (*sfe[1:], *san[:-1]))


@dataclass(frozen=True)
class SDInference:
    """One SD network (SFE blocks then SAN blocks) ready for inference: quantized weights
    transposed to ``(in, out)``, biases, thresholds (a snapshot: rebuild after an update)."""

    input_theta: np.float32
    quantized: bool
    weights: tuple[torch.Tensor, ...]
    biases: tuple[np.ndarray, ...]
    thetas: np.ndarray
    n_sfe: int
    out_weight_t: np.ndarray
    out_bias: np.ndarray

    @classmethod
    def from_blocks(cls, sfe: list, san: list) -> SDInference:
        """From the SFE's ``SDInput, SDDense...`` and the SAN's ``SDDense..., SDOutput``."""
        if not sd_layout(sfe, san):
            raise TypeError("SDInference needs SDInput, SDDense... (with biases), SDOutput")
        first, *sfe_dense = sfe
        *san_dense, out = san
        dense = [*sfe_dense, *san_dense]
        with torch.no_grad():
            weights = tuple(d.synapse.quantized_weight().t().contiguous() for d in dense)
            biases = tuple(_numpy(d.effective_bias()) for d in dense)
            thetas = np.array([float(d.neuron.threshold) for d in dense], np.float32)
            out_bias = (np.zeros(out.synapse.out_features, np.float32) if out.bias is None
                        else _numpy(out.bias))
            return cls(np.float32(float(first.neuron.threshold)), bool(first.neuron.quantized),
                       weights, biases, thetas, len(sfe_dense),
                       _numpy(out.synapse.quantized_weight().t()), out_bias)

    def __call__(self, robot: torch.Tensor, humans: torch.Tensor, mask: torch.Tensor,
                 trace: Trace | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Action mean ``(B, action_dim)`` and the decoded SFE output ``(B, width)`` of
        robot ``(B, 6)``, humans ``(B, H, F)`` (closest first) and mask ``(B, H)``.
        ``trace`` collects what a backward pass needs (:mod:`sinrl.snn.sd_path`)."""
        x, n_valid = _input_events(_numpy(robot), _numpy(humans), _numpy(mask))
        h = _neuron(x, np.zeros(x.shape[2], np.float32), self.input_theta, False,
                    self.quantized)
        decoded = None
        for layer, (weight_t, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            steps, b, width = h.shape
            z = (torch.from_numpy(h.reshape(steps * b, width)) @ weight_t).numpy()
            z = z.reshape(steps, b, -1)
            if trace is None:
                events = _neuron(z, bias, self.thetas[layer], True, self.quantized)
            else:  # the ReLU mask too, and the batch split over the thread budget
                events, active = np.empty_like(z), np.empty(z.shape, np.uint8)
                kernels.split_run(kernels.sd_forward, kernels.sd_forward_parallel, b, z, bias,
                                  self.thetas[layer], True, self.quantized, events, active,
                                  np.empty((0, 0, 0), np.float32))
                trace.inputs.append(torch.from_numpy(h))
                trace.actives.append(torch.from_numpy(active))
            h = events
            if layer == self.n_sfe - 1:
                decoded = _accumulated_mean(h, n_valid)
        mean, hidden = _readout(h, n_valid, self.out_weight_t, self.out_bias)
        if trace is not None:
            trace.n_valid, trace.hidden = n_valid, torch.from_numpy(hidden)
        return torch.from_numpy(mean), torch.from_numpy(decoded)


@dataclass
class Trace:
    """What :meth:`SDInference.__call__` leaves for a backward pass: each dense layer's input
    events ``(T, B, in)`` and ReLU mask ``(T, B, out)`` (uint8), the valid humans per sample
    ``(B,)`` and the readout's input mean ``(B, in)``."""

    inputs: list[torch.Tensor] = field(default_factory=list)
    actives: list[torch.Tensor] = field(default_factory=list)
    n_valid: np.ndarray | None = None
    hidden: torch.Tensor | None = None


def _numpy(x: torch.Tensor) -> np.ndarray:
    return np.ascontiguousarray(x.detach().numpy(), dtype=np.float32)
