"""SFE + SAN: gradients, padding invariance, the CUBA delay, the critic decoder."""

import pytest
import torch

from sinrl.envs import ObservationConfig
from sinrl.snn.blocks import Synapse, frozen_weights
from sinrl.snn.config import PAPER_PARAMS, SNNConfig
from sinrl.snn.networks import SpikingActor, decode_features, stack_agents, valid_window
from sinrl.snn.windows import accumulated_mean, window_mean

OBS = ObservationConfig()


@pytest.fixture(scope="module")
def batch(observation_batch):
    return observation_batch(32, seed=0, steps=5)


def actor(neuron, seed=0):
    torch.manual_seed(seed)
    return SpikingActor(6, OBS.human_features, SNNConfig(neuron=neuron))


@pytest.mark.parametrize("neuron", ["sd", "cuba"])
def test_gradients_reach_every_weight(batch, neuron):
    net = actor(neuron)
    robot, humans, mask = batch
    net(robot, humans, mask).pow(2).sum().backward()
    for name, p in net.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


@pytest.mark.parametrize("neuron", ["sd", "cuba"])
def test_padding_changes_neither_outputs_nor_event_counts(batch, neuron):
    net = actor(neuron)
    robot, humans, mask = batch
    humans, mask = humans[:, :5], mask[:, :5].clone()
    mask[:8, 3:] = 0  # some samples with only 3 humans
    humans = humans * mask[:, :, None]
    padded_h = torch.cat([humans, torch.zeros(32, 4, humans.shape[2])], 1)
    padded_m = torch.cat([mask, torch.zeros(32, 4)], 1)
    with torch.no_grad():
        a, b = net(robot, humans, mask), net(robot, padded_h, padded_m)
    torch.testing.assert_close(a, b, atol=1e-6, rtol=0)
    ca, cb = net.count(robot, humans, mask), net.count(robot, padded_h, padded_m)
    torch.testing.assert_close(ca.synops_neuromorphic, cb.synops_neuromorphic)
    torch.testing.assert_close(ca.neuron_updates, cb.neuron_updates)


@pytest.mark.parametrize("neuron", ["sd", "cuba"])
def test_the_farthest_human_can_change_the_action(batch, neuron):
    net = actor(neuron)
    robot, humans, mask = batch
    last = int(mask[0].sum()) - 1
    moved = humans.clone()
    moved[:, last, 2:] += 1.5  # farther away, faster
    with torch.no_grad():
        a, b = net(robot, humans, mask), net(robot, moved, mask)
    assert (a - b).abs().max() > 1e-3


def test_cuba_delay_and_window():
    cfg = SNNConfig(neuron="cuba")
    assert cfg.delay == 4 and cfg.sfe_delay == 2
    assert SNNConfig(neuron="sd").delay == 0
    mask = torch.tensor([[1.0, 1, 1, 0], [1, 0, 0, 0]])
    w = valid_window(mask, 4, 8)
    assert w.tolist() == [[0, 0, 0, 0, 1, 1, 1, 0], [0, 0, 0, 0, 1, 0, 0, 0]]


def test_stack_agents_layout():
    robot = torch.arange(6.0)[None]
    humans = torch.arange(2 * 3.0).reshape(1, 2, 3) + 10
    mask = torch.tensor([[1.0, 0.0]])
    x = stack_agents(robot, humans, mask, extra_bins=1)
    assert x.shape == (1, 9, 3)
    assert x[0, :, 0].tolist() == [0, 1, 2, 3, 4, 5, 10, 11, 12]
    assert x[0, :, 1:].abs().sum() == 0


def test_sd_decoder_is_the_mean_reconstructed_activation():
    events = torch.tensor([[[0.5, 0.0, -0.25, 9.0]]])
    window = torch.tensor([[1.0, 1.0, 1.0, 0.0]])
    assert decode_features(events, window, "sd").item() == pytest.approx((0.5 + 0.5 + 0.25) / 3)
    assert decode_features(events, window, "cuba").item() == pytest.approx(0.25 / 3)


def test_paper_parameters_are_the_defaults():
    cfg = SNNConfig(neuron="cuba")
    assert cfg.sfe == PAPER_PARAMS["cuba"]["sfe"] and cfg.san.threshold == 0.93
    assert SNNConfig.from_dict(cfg.to_dict()) == cfg


def test_unknown_neuron_type():
    with pytest.raises(ValueError, match=r"unknown neuron 'lif'.*sd, cuba"):
        SNNConfig(neuron="lif")


def test_inference_sees_every_optimizer_step(batch):
    # fused Adam updates weights without bumping their version counter: no stale cache
    net = actor("sd")
    robot, humans, mask = batch
    opt = torch.optim.Adam(net.parameters(), lr=0.05, fused=True)
    with torch.no_grad():
        before = net(robot, humans, mask)
    net(robot, humans, mask).sum().backward()
    opt.step()
    with torch.no_grad():
        after = net(robot, humans, mask)
    assert (after - before).abs().max() > 1e-3


@pytest.mark.parametrize("neuron", ["sd", "cuba"])
def test_frozen_weights_give_the_same_outputs_and_thaw_on_exit(batch, neuron):
    net = actor(neuron)
    robot, humans, mask = batch
    with torch.no_grad():
        plain = net(robot, humans, mask)
        with frozen_weights(net):
            frozen = net(robot, humans, mask)
            assert all(s.frozen is not None for s in net.modules() if isinstance(s, Synapse))
        assert torch.equal(plain, frozen)
        for p in net.parameters():
            p.add_(0.1)
        assert not torch.equal(net(robot, humans, mask), plain)  # no stale frozen weight


def test_accumulated_mean_is_the_mean_of_sigma_and_has_its_gradient():
    g = torch.Generator().manual_seed(0)
    x = torch.randn(3, 4, 6, generator=g, dtype=torch.float64, requires_grad=True)
    window = torch.tensor([[1.0, 1, 1, 0, 0, 0], [1, 1, 1, 1, 1, 1], [1, 0, 0, 0, 0, 0]],
                          dtype=torch.float64)
    expected = window_mean(x.cumsum(-1), window)
    torch.testing.assert_close(accumulated_mean(x, window), expected)
    assert torch.autograd.gradcheck(lambda v: accumulated_mean(v, window), (x,))


@pytest.mark.parametrize("neuron", ["sd", "cuba"])
def test_a_robot_alone_still_sees_its_goal(batch, neuron):
    """With no human present bin 0 carries the robot's observation: the action depends on
    where the goal is (before, the whole input was masked and every goal got one action)."""
    net = actor(neuron)
    robot, humans, mask = batch
    alone = torch.zeros_like(mask)
    left, right = robot.clone(), robot.clone()
    left[:, 1:3] = torch.tensor([0.0, 3.0])
    right[:, 1:3] = torch.tensor([0.0, -3.0])
    x = stack_agents(left, humans * 0, alone)
    assert torch.equal(x[:, :6, 0], left)  # the robot's part of bin 0
    assert not x[:, 6:].any() and not x[:, :, 1:].any()
    with torch.no_grad():
        a, b = net(left, humans * 0, alone), net(right, humans * 0, alone)
    assert (a - b).abs().max() > 1e-3


@pytest.mark.parametrize("stateless", [True, False])
def test_a_cuba_san_with_decays_of_one_reads_each_bin_alone(stateless):
    """With ``current_decay = voltage_decay = 1`` nothing is carried from bin to bin: the
    output for a bin is that bin's alone, whatever the other humans' bins hold (with the
    paper's decays it is not; docs/training.md)."""
    from dataclasses import replace

    from sinrl.snn.networks import SpikingActorNetwork

    san = PAPER_PARAMS["cuba"]["san"]
    if stateless:
        san = replace(san, current_decay=1.0, voltage_decay=1.0)
    torch.manual_seed(0)
    net = SpikingActorNetwork(16, SNNConfig(neuron="cuba", graded_spike=True, san=san))
    x = torch.rand(8, 16, 6) * 3
    delay = 2  # two CUBA dense blocks before the readout
    with torch.no_grad():
        full = net(x)
        for t in range(4):
            alone = torch.zeros_like(x)
            alone[..., t] = x[..., t]
            same = torch.allclose(net(alone)[..., t + delay], full[..., t + delay], atol=1e-6)
            assert same == stateless or t == 0

