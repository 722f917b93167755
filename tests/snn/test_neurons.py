"""Analytic single-neuron cases, surrogate gradients and parameter validation."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from sinrl.snn import CubaNeuron, SigmaDeltaNeuron, delta_encode, quantize_8bit
from sinrl.snn.neurons import cuba_layer


def test_cuba_constant_input_spike_times():
    # alpha_I = 1 empties the current each bin (U = x) and alpha_V = 0 keeps the voltage:
    # V grows by x per bin and resets above theta -> a spike every ceil(theta / x) bins
    neuron = CubaNeuron(threshold=1.0, current_decay=1.0, voltage_decay=0.0)
    x = torch.full((1, 1, 12), 0.3)
    spikes = neuron(x)[0, 0].numpy()
    np.testing.assert_array_equal(np.flatnonzero(spikes), [3, 7, 11])


def test_cuba_leaky_voltage_matches_closed_form_in_float_mode():
    neuron = CubaNeuron(threshold=10.0, current_decay=0.5, voltage_decay=0.25, quantized=False)
    x = torch.zeros(1, 1, 6)
    x[..., 0] = 1.0
    current, voltage = neuron.dynamics(x)
    t = np.arange(6)
    np.testing.assert_allclose(current[0, 0].numpy(), 0.5**t, rtol=1e-6)
    expected = [sum(0.5**k * 0.75 ** (n - k) for k in range(n + 1)) for n in t]
    np.testing.assert_allclose(voltage[0, 0].numpy(), expected, rtol=1e-6)


def test_cuba_voltage_exactly_at_threshold_neither_fires_nor_resets():
    # lava-dl fires and resets at V >= theta + 0.01/4096
    neuron = CubaNeuron(threshold=1.0, current_decay=1.0, voltage_decay=0.0)
    spikes = neuron(torch.full((1, 1, 5), 0.25))[0, 0].numpy()
    np.testing.assert_array_equal(np.flatnonzero(spikes), [4])


def test_cuba_threshold_is_floored_to_1_64():
    assert CubaNeuron(0.93, 0.1, 0.1).threshold == 59 / 64


def test_cuba_surrogate_gradient_formula():
    theta, tau_grad, scale_grad = 0.5, 0.3, 2.0
    neuron = CubaNeuron(theta, 0.0, 0.0, tau_grad, scale_grad)
    v = torch.tensor([[[0.1, 0.5, 0.9]]], requires_grad=True)
    neuron.spike(v).sum().backward()
    tau, c = 100 * tau_grad * theta, 0.1 * scale_grad
    th = theta + 0.01 / 4096
    expected = [c / (2 * tau) * math.exp(-abs(x - th) / tau) for x in (0.1, 0.5, 0.9)]
    np.testing.assert_allclose(v.grad[0, 0].numpy(), expected, rtol=1e-5)


def test_cuba_graded_surrogate_gradient_formula():
    theta, tau_grad, scale_grad = 0.5, 0.3, 2.0
    neuron = CubaNeuron(theta, 0.0, 0.0, tau_grad, scale_grad, graded_spike=True)
    v = torch.tensor([[[0.1, 0.9]]], requires_grad=True)
    neuron.spike(v).sum().backward()
    tau, c = 100 * tau_grad * theta, 0.1 * scale_grad
    th = theta + 0.01 / 4096
    np.testing.assert_allclose(v.grad[0, 0].numpy(), [c * math.exp((0.1 - th) / tau), c],
                               rtol=1e-5)


def test_sd_neuron_reconstructs_a_slow_ramp_within_threshold():
    theta = 0.25
    neuron = SigmaDeltaNeuron(theta)
    ramp = torch.linspace(0, 3, 60)
    x = torch.diff(ramp, prepend=torch.zeros(1))[None, None]  # cumsum(x) = ramp
    events = neuron(x)
    reconstructed = torch.cumsum(events, -1)[0, 0]
    assert torch.all(torch.abs(reconstructed - ramp) < theta)
    assert 0 < int((events != 0).sum()) < 60  # sparse: far fewer events than bins


def test_delta_backward_is_straight_through():
    a = torch.randn(2, 3, 5, requires_grad=True)
    g = torch.randn(2, 3, 5)
    (delta_encode(a, 0.1) * g).sum().backward()
    expected = g.clone()
    expected[..., :-1] -= g[..., 1:]
    torch.testing.assert_close(a.grad, expected)


def test_learnable_threshold_gradient_formula():
    neuron = SigmaDeltaNeuron(0.25, tau_grad=0.5, scale_grad=2.0, learn_threshold=True)
    x = torch.tensor([[[0.5, -0.1, 0.05]]])  # relu(cumsum) = 0.5, 0.4, 0.45
    out = neuron(x)
    out.sum().backward()
    # deltas d: 0.5 (event), -0.1 (none, residual -0.1), 0.05 - 0.1 = -0.05 (none)
    theta = 0.25
    d1 = 0.5
    expected = (-d1 * 2.0 * math.exp(-(d1 - theta) / 0.5) / theta) + 1.0 + 1.0
    assert neuron.threshold.grad.item() == pytest.approx(expected, rel=1e-5)


def test_quantize_8bit_rounds_clamps_and_passes_gradient():
    w = torch.tensor([0.01, 0.02, -0.05, 5.0, -5.0], requires_grad=True)
    q = quantize_8bit(w)
    np.testing.assert_allclose(q.detach().numpy(), [0.0, 1 / 32, -2 / 32, 254 / 64, -4.0])
    q.sum().backward()
    np.testing.assert_array_equal(w.grad.numpy(), np.ones(5))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"threshold": 0.0}, "threshold must be > 0"),
    ({"threshold": 0.001}, "1/64"),
    ({"threshold": 1.0, "tau_grad": -1.0}, "tau_grad must be > 0"),
    ({"threshold": 1.0, "scale_grad": 0.0}, "scale_grad must be > 0"),
    ({"threshold": 1.0, "current_decay": 1.5}, r"current_decay must be in \[0, 1\]"),
    ({"threshold": 1.0, "voltage_decay": -0.1}, r"voltage_decay must be in \[0, 1\]"),
])
def test_bad_cuba_parameters(kwargs, message):
    params = {"current_decay": 0.5, "voltage_decay": 0.5, **kwargs}
    with pytest.raises(ValueError, match=message):
        CubaNeuron(**params)


def test_bad_sd_parameters():
    with pytest.raises(ValueError, match="threshold must be > 0"):
        SigmaDeltaNeuron(-0.1)
    with pytest.raises(ValueError, match="tau_grad"):
        SigmaDeltaNeuron(0.1, tau_grad=0.0)


PARALLEL_CHECK = """
import numpy as np
from sinrl.snn import kernels
rng = np.random.default_rng(0)
x = rng.normal(0, 0.4, (7, 67, 33)).astype(np.float32)
bias = rng.normal(0, 0.1, 33).astype(np.float32)
skip = np.empty((0, 0, 0), np.float32)
weights, vec = rng.random((7, 67)).astype(np.float32), x[0] * 2  # a decoder's gradient
out = []
for parallel in (False, True):
    ev, act = np.empty_like(x), np.empty(x.shape, np.uint8)
    args = (x, bias, np.float32(0.14), True, True, ev, act, skip)
    kernels.sd_forward_parallel(*args, 2) if parallel else kernels.sd_forward(*args)
    gx = np.empty_like(x)
    back = (x, act, True, gx, weights, vec)
    kernels.sd_backward_parallel(*back, 2) if parallel else kernels.sd_backward(*back)
    out.append((ev, act, gx))
assert all(np.array_equal(a, b) for a, b in zip(*out)), "SD: parallel != serial"
assert np.abs(out[0][0]).sum() > 0
cols = x.reshape(7, -1)  # CUBA kernels: (T, N) columns, N = 67 * 33 in two parts
out = []
for parallel in (False, True):
    spikes, volt, gx = np.empty_like(cols), np.empty_like(cols), np.empty_like(cols)
    args = (cols * 4, 3000, 2000, 0.3125, True, False, True, spikes, volt)
    kernels.cuba_forward_parallel(*args, 2) if parallel else kernels.cuba_forward(*args)
    back = (cols, np.abs(cols), np.float32(0.5), np.float32(0.7), True, gx)
    kernels.cuba_backward_parallel(*back, 2) if parallel else kernels.cuba_backward(*back)
    out.append((spikes, volt, gx))
assert all(np.array_equal(a, b) for a, b in zip(*out)), "CUBA: parallel != serial"
assert out[0][0].sum() > 0
print("ok")
"""


def test_parallel_kernels_equal_the_serial_ones():
    # on two numba threads, with a row count that does not split evenly
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    run = subprocess.run([sys.executable, "-c", PARALLEL_CHECK], env=env, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr


@pytest.mark.parametrize("graded", [False, True])
@pytest.mark.parametrize("quantized", [True, False])
@pytest.mark.parametrize("delay", [True, False])
def test_cuba_layer_equals_the_neuron_then_the_delay(graded, quantized, delay):
    neuron = CubaNeuron(0.31, 0.77, 0.49, 0.55, 2.34, graded_spike=graded, quantized=quantized)
    x = (torch.randn(6, 5, 12, generator=torch.Generator().manual_seed(0)) * 0.6)
    upstream = torch.randn(6, 5, 12, generator=torch.Generator().manual_seed(1))
    x_ref, x_new = x.clone().requires_grad_(), x.clone().requires_grad_()
    ref = neuron(x_ref)
    if delay:
        ref = torch.cat([torch.zeros_like(ref[..., :1]), ref[..., :-1]], -1)
    (ref * upstream).sum().backward()
    out = cuba_layer(x_new, neuron, delay)
    (out * upstream).sum().backward()
    assert (out != 0).sum() > 10
    assert torch.equal(out, ref)
    torch.testing.assert_close(x_new.grad, x_ref.grad, atol=0, rtol=0)
    with torch.no_grad():
        assert torch.equal(cuba_layer(x, neuron, delay), ref)
