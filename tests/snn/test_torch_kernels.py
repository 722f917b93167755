"""The PyTorch kernels (any device) compute the compiled kernels' numbers: golden vectors,
random layers forward and backward, and a whole spiking policy's update step."""

import numpy as np
import pytest
import torch

import sinrl
from sinrl.snn import CubaNeuron
from sinrl.snn.neurons import (
    SigmaDeltaNeuron,
    compiled,
    cuba_layer,
    delta_encode,
    leaky_voltage,
    torch_kernels_on_cpu,
)

from .test_golden import (
    test_cuba_states_spikes_and_input_gradients,
    test_sd_input_dense_output_chain,
)


def both(fn):
    """``fn()`` with the compiled kernels, then with the PyTorch ones (on CPU)."""
    first = fn()
    with torch_kernels_on_cpu():
        second = fn()
    return first, second


def test_the_switch_picks_the_kernels_by_device():
    x = torch.zeros(2)
    assert compiled(x)
    with torch_kernels_on_cpu():
        assert not compiled(x)
    assert not compiled(torch.zeros(2, device="meta"))


@pytest.mark.parametrize("graded", [False, True])
def test_golden_vectors_with_the_torch_kernels(golden, graded):
    with torch_kernels_on_cpu():
        test_cuba_states_spikes_and_input_gradients(golden, graded)
        test_sd_input_dense_output_chain(golden)


def _grad_run(layer, x, upstream):
    x = x.clone().requires_grad_()
    out = layer(x)
    (out * upstream).sum().backward()
    return out.detach(), x.grad


@pytest.mark.parametrize("quantized", [True, False])
@pytest.mark.parametrize("graded", [False, True])
@pytest.mark.parametrize("delay", [True, False])
def test_cuba_layer_forward_and_backward_agree(quantized, graded, delay):
    neuron = CubaNeuron(0.31, 0.77, 0.49, 0.55, 2.34, graded_spike=graded, quantized=quantized)
    gen = torch.Generator().manual_seed(3)
    x, up = torch.randn(7, 4, 13, generator=gen) * 0.6, torch.randn(7, 4, 13, generator=gen)
    (out_a, g_a), (out_b, g_b) = both(lambda: _grad_run(
        lambda v: cuba_layer(v, neuron, delay), x, up))
    assert (out_a != 0).sum() > 10
    assert torch.equal(out_a, out_b)
    torch.testing.assert_close(g_b, g_a, atol=1e-6, rtol=1e-5)


@pytest.mark.parametrize("quantized", [True, False])
def test_leaky_voltage_and_sigma_delta_agree(quantized):
    gen = torch.Generator().manual_seed(4)
    x, up = torch.randn(5, 6, 11, generator=gen), torch.randn(5, 6, 11, generator=gen)
    sd = SigmaDeltaNeuron(0.1, learn_threshold=True, quantized=quantized)
    bias = torch.randn(6, 1, generator=gen).squeeze(1) * 0.1

    def run():
        sd.threshold.grad = None
        volt = leaky_voltage(x, 1000, 500, quantized)
        enc = _grad_run(lambda v: delta_encode(v, 0.05, quantized=quantized), x, up)
        xs = x.clone().requires_grad_()
        ev = sd(xs, bias)
        (ev * up).sum().backward()
        return volt, enc, ev.detach(), xs.grad, sd.threshold.grad.clone()

    (va, ea, sa, ga, ta), (vb, eb, sb, gb, tb) = both(run)
    assert torch.equal(va, vb) and torch.equal(ea[0], eb[0]) and torch.equal(sa, sb)
    assert (sa != 0).sum() > 10
    torch.testing.assert_close(eb[1], ea[1], atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(gb, ga, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(tb, ta, atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("algo", ["spiking-ppo-sd", "spiking-ppo-cuba"])
def test_a_policys_loss_and_gradients_agree(algo):
    from sinrl.train.runner import build_ppo_policy

    torch.manual_seed(0)
    policy = build_ppo_policy({"algo": algo, "obs_config": {}})
    env = sinrl.make_vec_env("circle_crossing", 6, seed=1)
    obs = torch.as_tensor(env.reset())
    actions = torch.as_tensor(np.random.default_rng(0).uniform(-1, 1, (6, 2)), dtype=torch.float32)

    def run():
        policy.zero_grad()
        values, log_prob, _ = policy.evaluate_actions(obs, actions)
        (values.sum() + log_prob.sum()).backward()
        return values.detach(), log_prob.detach(), [p.grad.clone() for p in policy.parameters()
                                                     if p.grad is not None]

    (va, la, ga), (vb, lb, gb) = both(run)
    torch.testing.assert_close(vb, va, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(lb, la, atol=1e-5, rtol=1e-5)
    assert len(ga) == len(gb) > 4
    for a, b in zip(ga, gb, strict=True):
        torch.testing.assert_close(b, a, atol=1e-4, rtol=1e-3)
