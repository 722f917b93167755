import torch

from sinrl.policies.lstm import farthest_first


def test_farthest_first_reverses_only_the_valid_humans():
    humans = torch.arange(4.0)[None, :, None].repeat(2, 1, 1)  # ids 0..3, closest first
    mask = torch.tensor([[1.0, 1, 1, 0], [1, 1, 1, 1]])
    seq, last = farthest_first(humans, mask)
    assert seq[0, :, 0].tolist() == [2, 1, 0, 3]
    assert seq[1, :, 0].tolist() == [3, 2, 1, 0]
    assert last.tolist() == [2, 3]
