"""Event counts on a hand-built two-layer net with known spikes."""

import torch
from torch import nn

from sinrl.snn.blocks import Synapse
from sinrl.snn.counting import count_events


class Fixed(nn.Module):
    """A block that outputs a fixed tensor, behind a synapse with given weights."""

    def __init__(self, weight, output):
        super().__init__()
        self.synapse = Synapse(weight.shape[1], weight.shape[0])
        with torch.no_grad():
            self.synapse.weight.copy_(weight)
        self.output = output

    def forward(self, x):
        return self.output


def two_layer_net():
    w_a = torch.tensor([[0.5, 0.0, 0.25], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0], [0.5, 0.0, 0.5]])
    w_b = torch.tensor([[0.5, 0.5, 0.0, 0.5], [0.0, 0.5, 0.0, 0.5]])
    x = torch.tensor([[[1.0, 0.0], [0.0, 0.3], [2.0, 0.0]]])      # (1, 3 inputs, 2 bins)
    s_a = torch.tensor([[[1.0, 0.0], [1.0, 1.0], [0.0, 0.0], [0.0, 0.7]]])  # graded 0.7 counts
    s_b = torch.tensor([[[1.0, 1.0], [0.0, 1.0]]])
    a, b = Fixed(w_a, s_a), Fixed(w_b, s_b)
    return [("a", a), ("b", b)], x


def test_counts_by_hand():
    path, x = two_layer_net()
    counts = count_events(path, lambda: path[1][1](path[0][1](x)), torch.tensor([2]))
    assert counts.names == ["input", "a", "b"]
    # fan-out: input -> w_a columns (3, 1, 2); a -> w_b columns (1, 2, 0, 2); b -> none
    assert counts.fan_out[0].tolist() == [3, 1, 2]
    assert counts.fan_out[1].tolist() == [1, 2, 0, 2]
    assert counts.fan_out[2].tolist() == [0, 0]
    # events: input (2 at t0: n0, n2; 1 at t1: n1); a (2 at t0; 2 at t1); b (1; 2)
    assert counts.events[0].tolist() == [[2, 1], [2, 2], [1, 2]]
    # neuromorphic synops: input 3 + 2 + 1 = 6; a: t0 n0 1 + n1 2, t1 n1 2 + n3 2 = 7; b: 0
    assert counts.synops_neuromorphic.item() == 13
    # conventional: 2 bins x (6 + 5) connections
    assert counts.synops_conventional.item() == 22
    # neuron updates: 2 bins x (0 injected + 4 + 2)
    assert counts.neuron_updates.item() == 12
    assert counts.neurons.tolist() == [0, 4, 2]


def test_bins_beyond_the_processed_ones_are_not_counted():
    path, x = two_layer_net()
    counts = count_events(path, lambda: path[1][1](path[0][1](x)), torch.tensor([1]))
    assert counts.synops_neuromorphic.item() == 6 - 1 + 3  # input t0: 3 + 2; a t0: 1 + 2
    assert counts.neuron_updates.item() == 6
