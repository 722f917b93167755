"""The sigma-delta path (SFE -> SAN and the critic's decoder) as one autograd node.

PPO's update re-runs the spiking path on every minibatch with autograd on. As torch blocks
a minibatch made 1,489 torch operations (the profiler's count; 1,127 with this node): views,
casts, autograd nodes per block and several full ``(T, B, 128)`` copies and products around
the ~20 matrix products that are the real work; on one thread the update spent about as long
outside the products as in them (``docs/threads.md``).
Here the forward is the lean inference of :mod:`sinrl.snn.inference` (input encoding,
neuron kernels and decoders compiled, one matrix product per synapse) and the backward is
written out by hand: for each layer the neuron kernel's gradient, the bias gradient and the
two products. The numbers are the blocks': the same events (exact), gradients equal to
float rounding (``tests/snn/test_sd_path.py``).

Shapes: observations come in as robot ``(B, 6)``, humans ``(B, H, F)``, mask ``(B, H)``;
inside, every signal is time-first ``(T, B, width)`` with ``T`` the most humans present.
"""

from __future__ import annotations

import numpy as np
import torch
from numba import njit

from sinrl.snn.blocks import SDDense, SDInput, SDOutput
from sinrl.snn.inference import _accumulated_mean, _input_events, _neuron, _numpy
from sinrl.snn.neurons import sd_events, sd_grad
from sinrl.snn.quantize import quantize_8bit

_OPTIONS = {"cache": True, "boundscheck": False, "error_model": "numpy"}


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
    """Whether the blocks fit the fused path: ``SDInput, SDDense...`` then
    ``SDDense..., SDOutput``, biases everywhere, no learnable threshold, no weight exponent
    but the readout's."""
    if not sfe or not san:
        return False
    first, *sfe_dense = sfe
    *san_dense, out = san
    dense = [*sfe_dense, *san_dense]
    return (isinstance(first, SDInput) and isinstance(out, SDOutput) and bool(sfe_dense)
            and all(isinstance(d, SDDense) and d.bias is not None
                    and d.synapse.weight_exponent == 0
                    and not d.neuron.threshold.requires_grad for d in dense)
            and not first.neuron.threshold.requires_grad)


class _Spec:
    """What the node needs besides the parameters (thresholds, exponent, layout)."""

    def __init__(self, sfe: list, san: list) -> None:
        first, *sfe_dense = sfe
        *san_dense, out = san
        self.input_theta = np.float32(float(first.neuron.threshold))
        self.quantized = bool(first.neuron.quantized)
        dense = [*sfe_dense, *san_dense]
        self.thetas = [float(d.neuron.threshold) for d in dense]
        self.layer_quantized = [bool(d.neuron.quantized) for d in dense]
        self.n_sfe = len(sfe_dense)
        self.out_scale = 2.0 ** out.synapse.weight_exponent
        self.out_bias = out.bias is not None


class _SDPath(torch.autograd.Function):
    """``(action mean, decoded SFE output)`` of observation parts; gradients for the
    dense layers' weights and biases and the readout's (straight through the 8-bit
    quantization, as the blocks)."""

    @staticmethod
    def forward(ctx, robot, humans, mask, spec: _Spec, *params):  # noqa: D102
        *dense, w_out, b_out = params if spec.out_bias else (*params, None)
        x, n_valid = _input_events(_numpy(robot), _numpy(humans), _numpy(mask))
        e = torch.from_numpy(_neuron(x, np.zeros(x.shape[2], np.float32), spec.input_theta,
                                     False, spec.quantized))
        steps, b = e.shape[:2]
        inputs, weights, actives = [], [], []
        decoded = None
        for layer in range(len(spec.thetas)):
            weight, bias = dense[2 * layer], dense[2 * layer + 1]
            wq = quantize_8bit(weight.detach())
            z = (e.reshape(steps * b, -1) @ wq.t()).reshape(steps, b, -1)
            events, active, _ = sd_events(z, bias, spec.thetas[layer], True,
                                          spec.layer_quantized[layer])
            inputs.append(e)
            weights.append(wq)
            actives.append(active)
            e = events
            if layer == spec.n_sfe - 1:
                decoded = torch.from_numpy(_accumulated_mean(e.numpy(), n_valid))
        hidden = torch.from_numpy(_accumulated_mean(e.numpy(), n_valid))
        wq_out = quantize_8bit(w_out.detach()) * spec.out_scale
        mean = hidden @ wq_out.t()
        if b_out is not None:
            mean = mean + b_out.detach()
        ctx.spec = spec
        ctx.acc = torch.from_numpy(_accumulation_weights(n_valid, steps))
        ctx.save_for_backward(hidden, wq_out, *inputs, *weights, *actives)
        return mean, decoded

    @staticmethod
    def backward(ctx, grad_mean, grad_decoded):  # noqa: D102
        spec = ctx.spec
        hidden, wq_out, *saved = ctx.saved_tensors
        n = len(spec.thetas)
        inputs, weights, actives = saved[:n], saved[n:2 * n], saved[2 * n:]
        grads: list[torch.Tensor | None] = [None] * (2 * n)
        grad_w_out = (grad_mean.t() @ hidden) * spec.out_scale
        out_grads = [grad_w_out, grad_mean.sum(0)] if spec.out_bias else [grad_w_out]
        # the decoders' gradients enter the neuron kernel as (bin weight) x (vector)
        g, vec = None, (grad_mean @ wq_out).contiguous()
        for layer in range(n - 1, -1, -1):
            if layer == spec.n_sfe - 1 and grad_decoded is not None:
                vec = grad_decoded.contiguous() if vec is None else vec + grad_decoded
            x = inputs[layer]
            shape = (x.shape[0], x.shape[1], weights[layer].shape[0])
            gz = sd_grad(g, actives[layer], True, None if vec is None else ctx.acc, vec,
                         shape)
            vec = None
            flat = gz.reshape(-1, gz.shape[-1])
            grads[2 * layer + 1] = gz[0].sum(0)
            grads[2 * layer] = flat.t() @ x.reshape(-1, x.shape[-1])
            if layer:
                g = (flat @ weights[layer]).reshape(x.shape)
        return None, None, None, None, *grads, *out_grads


def sd_path(sfe: list, san: list, robot: torch.Tensor, humans: torch.Tensor,
            mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Action mean ``(B, action_dim)`` and decoded SFE output ``(B, width)`` of the SD blocks
    ``sfe`` and ``san`` (see :func:`fused_blocks`), differentiable in their weights and
    biases; robot ``(B, 6)``, humans ``(B, H, F)`` closest first, mask ``(B, H)``."""
    first, *sfe_dense = sfe
    *san_dense, out = san
    params: list[torch.Tensor] = []
    for d in (*sfe_dense, *san_dense):
        params += [d.synapse.weight, d.bias]
    params.append(out.synapse.weight)
    if out.bias is not None:
        params.append(out.bias)
    return _SDPath.apply(robot, humans, mask, _Spec(sfe, san), *params)


__all__ = ["fused_blocks", "sd_path"]
