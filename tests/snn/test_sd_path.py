"""The fused SD path equals the torch blocks, forward and backward; the PPO policy's update
uses it where it applies and the blocks elsewhere."""

import pytest
import torch

from sinrl.snn.blocks import frozen_weights
from sinrl.snn.config import SNNConfig
from sinrl.snn.networks import SpikingActor
from sinrl.snn.sd_path import backward_precision, fused_blocks, sd_path
from tests.snn.test_inference import OBS, make_policy, reference, trained_like_actor


def gradients(net, outputs, upstream):
    net.zero_grad()
    sum((o * g).sum() for o, g in zip(outputs, upstream, strict=True)).backward()
    return {n: p.grad.clone() for n, p in net.named_parameters()}


@pytest.mark.parametrize("config, dense_exponent", [
    ({}, 0), ({"quantized": False}, 0),
    ({"sfe_layers": (64,), "san_layers": (32, 16, 8), "readout_exponent": 1}, 0),
    ({}, 1)])  # a weight exponent on a dense synapse too
def test_fused_path_equals_the_blocks(batch, config, dense_exponent):
    net = trained_like_actor(**config)
    net.sfe.blocks[1].synapse.weight_exponent = dense_exponent
    with torch.no_grad():
        net.san.blocks[-1].synapse.weight.uniform_(-1, 1)  # gradients reach every layer
    blocks, fused = list(net.sfe.blocks), list(net.san.blocks)
    assert fused_blocks(blocks, fused)
    expected = reference(net, *batch)
    upstream = [torch.randn_like(o) for o in expected]
    want = gradients(net, expected, upstream)
    got_out = sd_path(blocks, fused, *batch)
    got = gradients(net, got_out, upstream)
    for a, b in zip(got_out, expected, strict=True):
        # float32 sums of up to 128 products in another order (numba loops vs torch's GEMM,
        # whose blocking depends on the threads and kernels of the process): 1e-6 absolute
        # was exceeded once by 1.03e-6 in a parallel test run; 1e-5 is still ~100x below any
        # real difference (one event more or less moves an output by >= 1/4096 weight steps)
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)
    for name, g in want.items():
        scale = g.abs().max().item()
        assert scale > 0, name  # every parameter is exercised
        # float rounding: the decoders' gradients are summed in another order
        torch.testing.assert_close(got[name], g, atol=2e-6 * scale, rtol=1e-5, msg=name)


def test_bfloat16_backward_keeps_the_forward_and_the_gradients_direction(batch):
    net = trained_like_actor()
    with torch.no_grad():
        net.san.blocks[-1].synapse.weight.uniform_(-1, 1)
    sfe, san = list(net.sfe.blocks), list(net.san.blocks)
    full = sd_path(sfe, san, *batch)
    upstream = [torch.randn_like(o) for o in full]
    want = gradients(net, full, upstream)
    with backward_precision("bfloat16"):
        low = sd_path(sfe, san, *batch)
    got = gradients(net, low, upstream)  # the context is read in the forward, kept for backward
    for a, b in zip(low, full, strict=True):
        torch.testing.assert_close(a, b, atol=0, rtol=0)  # the forward stays float32
    differ = False
    for name, g in want.items():
        assert got[name].dtype == torch.float32, name
        cosine = torch.nn.functional.cosine_similarity(got[name].flatten(), g.flatten(), dim=0)
        assert cosine > 0.999, (name, cosine)  # bfloat16 keeps 8 bits: ~0.4 % per factor
        rel = (got[name] - g).norm() / g.norm()
        assert rel < 0.02, (name, rel)
        differ |= bool(rel > 0)
    assert differ  # the products did run in bfloat16


def test_fused_path_ignores_padding_slots(batch):
    net = trained_like_actor()
    robot, humans, mask = batch
    wide_h = torch.cat([humans, torch.zeros(24, 3, humans.shape[2])], 1)
    wide_m = torch.cat([mask, torch.zeros(24, 3)], 1)
    sfe, san = list(net.sfe.blocks), list(net.san.blocks)
    for a, b in zip(sd_path(sfe, san, robot, humans, mask),
                    sd_path(sfe, san, robot, wide_h, wide_m), strict=True):
        torch.testing.assert_close(a, b, atol=0, rtol=0)


def test_fused_path_needs_fixed_thresholds_and_sd_blocks():
    torch.manual_seed(0)
    cuba = SpikingActor(6, OBS.human_features, SNNConfig(neuron="cuba"))
    assert not fused_blocks(list(cuba.sfe.blocks), list(cuba.san.blocks))
    net = trained_like_actor()
    neuron = net.san.blocks[0].neuron
    neuron.threshold = torch.nn.Parameter(neuron.threshold.clone())  # a learnable threshold
    assert not fused_blocks(list(net.sfe.blocks), list(net.san.blocks))


def test_policy_update_runs_the_fused_path_with_the_blocks_numbers():
    policy = make_policy()
    import sinrl

    obs = torch.as_tensor(sinrl.make_vec_env("random", 16, seed=2).reset())
    actions = torch.randn(16, 2)
    assert policy._lean_latents(obs) is not None  # autograd on, SD blocks: fused
    fused = policy.evaluate_actions(obs, actions)
    fused_grads = gradients(policy, fused, [torch.ones_like(o) for o in fused])
    blocks = super(type(policy), policy).evaluate_actions(obs, actions)
    block_grads = gradients(policy, blocks, [torch.ones_like(o) for o in blocks])
    for a, b in zip(fused, blocks, strict=True):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)
    for name, g in block_grads.items():
        torch.testing.assert_close(fused_grads[name], g, atol=1e-4, rtol=1e-4, msg=name)
    for a, b in zip(policy.latents(obs),  # what the imitation trains through
                    policy.mlp_extractor(policy.extract_features(obs)), strict=True):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)
    update = policy._lean_latents(obs)
    with torch.no_grad():
        assert policy._lean_latents(obs) is None  # inference, weights not frozen: blocks
        with frozen_weights(policy):
            rollout = policy._lean_latents(obs)  # rollout: the lean inference
    for a, b in zip(update, rollout, strict=True):  # the update sees the rollout's numbers
        torch.testing.assert_close(a.detach(), b, atol=0, rtol=0)


def test_cuba_policy_update_keeps_the_blocks():
    policy = make_policy("cuba")
    import sinrl

    obs = torch.as_tensor(sinrl.make_vec_env("random", 4, seed=5).reset())
    assert policy._lean_latents(obs) is None
