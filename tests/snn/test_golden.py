"""The neurons reproduce lava-dl 0.6.0's golden vectors exactly."""

import numpy as np
import pytest
import torch

from sinrl.snn import CubaNeuron
from sinrl.snn.blocks import SDDense, SDInput, SDOutput


@pytest.mark.parametrize("graded", [False, True])
def test_cuba_states_spikes_and_input_gradients(golden, graded):
    g, params = golden
    pre = "cuba_graded_" if graded else "cuba_"
    neuron = CubaNeuron(**params["cuba_params"], graded_spike=graded)
    x = torch.tensor(g[pre + "input"], requires_grad=True)
    current, voltage = neuron.dynamics(x)
    spike = neuron.spike(voltage)
    np.testing.assert_array_equal(current.detach().numpy(), g[pre + "current"])
    np.testing.assert_array_equal(voltage.detach().numpy(), g[pre + "voltage"])
    np.testing.assert_array_equal(spike.detach().numpy(), g[pre + "spike"])
    (spike * torch.tensor(g[pre + "upstream_grad"])).sum().backward()
    np.testing.assert_allclose(x.grad.numpy(), g[pre + "input_grad"], atol=1e-6, rtol=0)


def test_sd_input_dense_output_chain(golden):
    g, params = golden
    p = params["sd_params"]
    inp = SDInput(p["threshold"], p["tau_grad"], p["scale_grad"])
    dense = SDDense(5, 3, p["threshold"], p["tau_grad"], p["scale_grad"], bias=False)
    out = SDOutput(3, 2)
    with torch.no_grad():
        dense.weight.copy_(torch.tensor(g["sd_w1"]))
        out.weight.copy_(torch.tensor(g["sd_w2"]))
    e0 = inp(torch.tensor(g["sd_input"]))
    e1 = dense(e0)
    y = out(e1)
    np.testing.assert_array_equal(e0.detach().numpy(), g["sd_events0"])
    np.testing.assert_array_equal(e1.detach().numpy(), g["sd_events1"])
    np.testing.assert_array_equal(y.detach().numpy(), g["sd_output"])
