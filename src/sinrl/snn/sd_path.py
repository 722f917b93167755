"""The sigma-delta path (SFE -> SAN and the critic's decoder) as one autograd node.

PPO's update re-runs the spiking path on every minibatch with autograd on. As torch blocks
a minibatch made 1,489 torch operations (the profiler's count; 1,127 with this node): views,
casts, autograd nodes per block and several full ``(T, B, 128)`` copies and products around
the ~20 matrix products that are the real work; on one thread the update spent about as long
outside the products as in them (``docs/threads.md``).
Here the forward *is* the lean inference of :mod:`sinrl.snn.inference` (input encoding,
neuron kernels and decoders compiled, one matrix product per synapse), the same numbers as
the rollout that collected the minibatch, and the backward is written out by hand: for each
layer the neuron kernel's gradient, the bias gradient and the two products. Against the
blocks: the same events (exact), outputs and gradients equal to float rounding
(``tests/snn/test_sd_path.py``).

The backward's products can run in bfloat16 (:func:`backward_precision`, the PPO setting
``ppo.update_precision``): on a CPU with AVX512-BF16 a product is 4x faster there, and the
backward holds two of every layer's three products; the forward stays float32, so the
events, the action means and PPO's first-epoch ratios stay the rollout's exactly. Measured
in ``docs/benchmarks.md`` ("bfloat16 updates").

Shapes: observations come in as robot ``(B, 6)``, humans ``(B, H, F)``, mask ``(B, H)``;
inside, every signal is time-first ``(T, B, width)`` with ``T`` the most humans present.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import torch
from numba import njit

from sinrl.snn.inference import SDInference, Trace, sd_layout
from sinrl.snn.neurons import sd_grad

_OPTIONS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
#: the dtype of the backward's products (the innermost :func:`backward_precision`)
_BACKWARD_DTYPE = [torch.float32]
PRECISIONS = {"float32": torch.float32, "bfloat16": torch.bfloat16}


@contextmanager
def backward_precision(name: str) -> Iterator[None]:
    """Inside, the fused path's backward multiplies in ``name`` (a key of
    :data:`PRECISIONS`), accumulating in float32; its gradients come back float32."""
    _BACKWARD_DTYPE.append(PRECISIONS[name])
    try:
        yield
    finally:
        _BACKWARD_DTYPE.pop()


@njit(**_OPTIONS)
def _accumulation_weights(n_valid, steps):
    """``(T, B)`` weights of the accumulated mean: ``(n - t) / n`` on bins ``t < n``."""
    w = np.zeros((steps, n_valid.shape[0]), np.float32)
    for i in range(n_valid.shape[0]):
        n = max(n_valid[i], 1)
        for t in range(min(n, steps)):
            w[t, i] = np.float32(n - t) / np.float32(n)
    return w


def fused_blocks(sfe: list, san: list) -> bool:
    """Whether the blocks fit the fused path: :func:`~sinrl.snn.inference.sd_layout` with no
    learnable threshold (its gradient is the blocks')."""
    return sd_layout(sfe, san) and not any(
        b.neuron.threshold.requires_grad for b in (*sfe, *san[:-1]))


class _SDPath(torch.autograd.Function):
    """``(action mean, decoded SFE output)`` of observation parts; gradients for the
    dense layers' weights and biases and the readout's (straight through the 8-bit
    quantization, as the blocks)."""

    @staticmethod
    def forward(ctx, robot, humans, mask, blocks, *params):  # noqa: D102
        sfe, san = blocks
        plan = SDInference.from_blocks(sfe, san)  # this minibatch's quantized weights
        trace = Trace()
        mean, decoded = plan(robot, humans, mask, trace)
        dense = [*sfe[1:], *san[:-1]]
        ctx.scales = [2.0 ** d.synapse.weight_exponent for d in dense]
        ctx.dtype = _BACKWARD_DTYPE[-1]
        ctx.out_scale = 2.0 ** san[-1].synapse.weight_exponent
        ctx.n_sfe, ctx.out_bias = plan.n_sfe, san[-1].bias is not None
        steps = trace.inputs[0].shape[0]
        ctx.acc = torch.from_numpy(_accumulation_weights(trace.n_valid, steps))
        wq_out = torch.from_numpy(plan.out_weight_t).t()
        ctx.save_for_backward(trace.hidden, wq_out, *trace.inputs, *plan.weights, *trace.actives)
        return mean, decoded

    @staticmethod
    def backward(ctx, grad_mean, grad_decoded):  # noqa: D102
        hidden, wq_out, *saved = ctx.saved_tensors
        n = len(ctx.scales)
        inputs, weights_t, actives = saved[:n], saved[n:2 * n], saved[2 * n:]
        grads: list[torch.Tensor | None] = [None] * (2 * n)
        grad_w_out = (grad_mean.t() @ hidden) * ctx.out_scale
        out_grads = [grad_w_out, grad_mean.sum(0)] if ctx.out_bias else [grad_w_out]
        # the decoders' gradients enter the neuron kernel as (bin weight) x (vector)
        g, vec = None, (grad_mean @ wq_out).contiguous()
        for layer in range(n - 1, -1, -1):
            if layer == ctx.n_sfe - 1 and grad_decoded is not None:
                vec = grad_decoded.contiguous() if vec is None else vec + grad_decoded
            x = inputs[layer]
            shape = (x.shape[0], x.shape[1], weights_t[layer].shape[1])
            gz = sd_grad(g, actives[layer], True, None if vec is None else ctx.acc, vec,
                         shape)
            vec = None
            flat = gz.reshape(-1, gz.shape[-1])
            grads[2 * layer + 1] = gz[0].sum(0)
            low = flat.to(ctx.dtype)  # once for both products
            grads[2 * layer] = (low.t() @ x.reshape(-1, x.shape[-1]).to(ctx.dtype)).float() * (
                ctx.scales[layer])
            if layer:
                g = (low @ weights_t[layer].t().to(ctx.dtype)).float().reshape(x.shape)
        return None, None, None, None, *grads, *out_grads


def sd_path(sfe: list, san: list, robot: torch.Tensor, humans: torch.Tensor,
            mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Action mean ``(B, action_dim)`` and decoded SFE output ``(B, width)`` of the SD blocks
    ``sfe`` and ``san`` (see :func:`fused_blocks`), differentiable in their weights and
    biases; robot ``(B, 6)``, humans ``(B, H, F)`` closest first, mask ``(B, H)``."""
    params: list[torch.Tensor] = []
    for d in (*sfe[1:], *san[:-1]):
        params += [d.synapse.weight, d.bias]
    out = san[-1]
    params += [out.synapse.weight] + ([out.bias] if out.bias is not None else [])
    return _SDPath.apply(robot, humans, mask, (sfe, san), *params)


__all__ = ["PRECISIONS", "backward_precision", "fused_blocks", "sd_path"]
