"""The lean SD inference equals the torch blocks; the PPO policy uses it only when it may."""

import numpy as np
import pytest
import torch

import sinrl
from sinrl.envs import ObservationConfig
from sinrl.policies.spiking import SpikingActorCriticPolicy
from sinrl.snn.blocks import frozen_weights
from sinrl.snn.config import SNNConfig
from sinrl.snn.inference import SDInference
from sinrl.snn.networks import SpikingActor, decode_features, valid_window

OBS = ObservationConfig()


def trained_like_actor(seed=0, **config):
    """An SD actor with nonzero biases and a readout that is not all zeros."""
    torch.manual_seed(seed)
    net = SpikingActor(6, OBS.human_features, SNNConfig(neuron="sd", **config))
    with torch.no_grad():
        for name, p in net.named_parameters():
            if name.endswith("bias"):
                p.uniform_(-0.3, 0.3)
    return net


def reference(net, robot, humans, mask):
    """Action mean and decoded SFE features through the torch blocks."""
    h = net.features(robot, humans, mask)
    window = valid_window(mask, 0, h.shape[-1])
    return net(robot, humans, mask), decode_features(h, window, "sd")


@pytest.mark.parametrize("config", [{}, {"quantized": False}, {"sfe_layers": (64,),
                                                                "san_layers": (32, 16, 8)}])
def test_lean_inference_equals_the_blocks(batch, config):
    net = trained_like_actor(**config)
    with torch.no_grad():
        mean, decoded = reference(net, *batch)
        plan = SDInference.from_blocks(list(net.sfe.blocks), list(net.san.blocks))
        lean_mean, lean_decoded = plan(*batch)
    assert lean_mean.abs().max() > 1e-3 and lean_decoded.abs().max() > 1e-3
    torch.testing.assert_close(lean_mean, mean, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(lean_decoded, decoded, atol=1e-5, rtol=1e-5)


def test_lean_inference_ignores_padding_slots(batch):
    net = trained_like_actor()
    robot, humans, mask = batch
    plan = SDInference.from_blocks(list(net.sfe.blocks), list(net.san.blocks))
    wide_h = torch.cat([humans, torch.zeros(24, 3, humans.shape[2])], 1)
    wide_m = torch.cat([mask, torch.zeros(24, 3)], 1)
    a, b = plan(robot, humans, mask), plan(robot, wide_h, wide_m)
    torch.testing.assert_close(a[0], b[0], atol=0, rtol=0)
    torch.testing.assert_close(a[1], b[1], atol=0, rtol=0)


def test_lean_inference_rejects_cuba_blocks():
    torch.manual_seed(0)
    net = SpikingActor(6, OBS.human_features, SNNConfig(neuron="cuba"))
    with pytest.raises(TypeError, match="SDInput"):
        SDInference.from_blocks(list(net.sfe.blocks), list(net.san.blocks))


def make_policy(neuron="sd"):
    env = sinrl.make_vec_env("random", 2, seed=0)
    torch.manual_seed(1)
    policy = SpikingActorCriticPolicy(env.observation_space, env.action_space, lambda _: 1e-3,
                                      snn_config={"neuron": neuron})
    with torch.no_grad():  # a readout that responds to the input
        policy.mlp_extractor.san.blocks[-1].synapse.weight.uniform_(-2, 2)
    return policy


def test_policy_uses_the_lean_path_only_with_frozen_weights_and_no_autograd(batch):
    policy = make_policy()
    env = sinrl.make_vec_env("random", 16, seed=2)
    obs = torch.as_tensor(env.reset())
    with torch.no_grad():
        assert policy._lean_latents(obs) is None  # weights may change: the blocks run
        blocks = (policy.get_distribution(obs).distribution.mean, policy.predict_values(obs))
        with frozen_weights(policy):
            assert policy._lean_latents(obs) is not None
            lean = (policy.get_distribution(obs).distribution.mean, policy.predict_values(obs))
            actions, values, log_prob = policy(obs, deterministic=True)
    torch.testing.assert_close(lean[0], blocks[0], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(lean[1], blocks[1], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(actions, blocks[0])
    torch.testing.assert_close(values, blocks[1])
    assert log_prob.shape == (16,)


def test_policy_rebuilds_the_lean_path_after_an_update():
    policy = make_policy()
    obs = torch.as_tensor(sinrl.make_vec_env("random", 4, seed=5).reset())
    with torch.no_grad():
        with frozen_weights(policy):
            before = policy.get_distribution(obs).distribution.mean
        for p in policy.mlp_extractor.san.parameters():
            p.add_(0.05)
        with frozen_weights(policy):
            after = policy.get_distribution(obs).distribution.mean
        expected = policy.get_distribution(obs).distribution.mean
    assert (after - before).abs().max() > 1e-3
    torch.testing.assert_close(after, expected, atol=1e-5, rtol=1e-5)


def test_cuba_policy_keeps_the_blocks():
    policy = make_policy("cuba")
    obs = torch.as_tensor(sinrl.make_vec_env("random", 4, seed=5).reset())
    with torch.no_grad(), frozen_weights(policy):
        assert policy._lean_latents(obs) is None
        assert np.isfinite(policy.predict_values(obs).numpy()).all()


def test_lean_inference_equals_the_blocks_for_a_robot_alone(batch):
    net = trained_like_actor()
    robot, humans, mask = batch
    mask = mask.clone()
    mask[:10] = 0  # ten samples without any human
    humans = humans * mask[:, :, None]
    with torch.no_grad():
        mean, decoded = reference(net, robot, humans, mask)
        plan = SDInference.from_blocks(list(net.sfe.blocks), list(net.san.blocks))
        lean_mean, lean_decoded = plan(robot, humans, mask)
    torch.testing.assert_close(lean_mean, mean, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(lean_decoded, decoded, atol=1e-5, rtol=1e-5)
