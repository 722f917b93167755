"""netx export: lava-dl's layout, and the reference simulator reproducing the policy's
actions and per-layer event counts bit for bit on recorded observations."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch
from threadpoolctl import threadpool_limits

from sinrl import load_policy
from sinrl.cli import main
from sinrl.eval.evaluate import recorded_observations
from sinrl.export import export_netx, load_netx, run_netx
from sinrl.export.netx import chip_layers, decode, from_chip, host_input, to_chip
from sinrl.policies.counting import spiking_counts
from sinrl.snn.blocks import frozen_weights

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"


def recorded(policy, scenarios=("circle_crossing", "random"), episodes=4) -> np.ndarray:
    """Observations the policy acted on in a few evaluation episodes (1 to 9 humans)."""
    return recorded_observations(policy, episodes, scenarios)


def policy_means(policy, obs: np.ndarray) -> np.ndarray:
    with torch.no_grad(), frozen_weights(policy):  # the deployed (evaluation) path
        return policy.get_distribution(torch.as_tensor(obs)).distribution.mean.numpy()


@pytest.mark.parametrize("algo", ["spiking-ppo-sd", "spiking-ppo-cuba"])
def test_the_simulator_reproduces_actions_and_events_bit_for_bit(algo, tmp_path):
    # Bit for bit under one summation order: a graded CUBA layer's sums need ~29 bits, more
    # than float32 holds, so numpy's and torch's products agree exactly only when both run
    # single-threaded (docs/deploy.md, "Exactness"); the test pins both, whatever the caller's
    # environment sets.
    policy = load_policy(RESULTS / algo)
    obs = recorded(policy)
    net = load_netx(export_netx(policy, tmp_path / "policy.net"))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with threadpool_limits(1):
            means, events = run_netx(net, obs)
            want = policy_means(policy, obs)
    finally:
        torch.set_num_threads(threads)
    np.testing.assert_array_equal(means, want)
    np.testing.assert_array_equal(events, spiking_counts(policy, obs).events.sum(-1).numpy())
    assert events.sum() > 0


@pytest.mark.parametrize("algo", ["spiking-ppo-sd", "spiking-ppo-cuba"])
def test_what_the_host_sends_and_reads_back_round_trips_through_a_chip(algo, tmp_path):
    # a chip emulated as Lava's sinks record it: integer messages, SD's layers one step late
    policy = load_policy(RESULTS / algo)
    obs = recorded(policy, ("circle_crossing",), 2)
    net = load_netx(export_netx(policy, tmp_path / "policy.net"))
    host, n_valid, _ = host_input(net, obs)
    sent = to_chip(net, host[-1])
    graded = net.neuron == "sd" or net.layers[net.host_layers - 1].graded
    assert sent.dtype == np.int64  # and lossless: the host's events lie on the message grid
    np.testing.assert_array_equal(sent.transpose(1, 0, 2) / (4096 if graded else 1), host[-1])
    layers = chip_layers(net, host[-1])
    bins = host[0].shape[0]
    messages = []
    for k, out in enumerate(layers):
        lag = k + 1 if net.neuron == "sd" else 0
        late = np.zeros((out.shape[1], bins + len(layers) + 1, out.shape[2]), np.int64)
        scale = 4096 if net.neuron == "sd" or net.layers[net.host_layers + k].graded else 1
        late[:, lag: lag + bins] = np.rint(out * scale).transpose(1, 0, 2)
        messages.append(late)
    back = from_chip(net, messages, bins)
    for got, want in zip(back, layers, strict=True):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(decode(net, back[-1], n_valid)[0], run_netx(net, obs)[0])


@pytest.mark.parametrize("algo, neuron", [("spiking-ppo-sd", b"SDNN"),
                                          ("spiking-ppo-cuba", b"CUBA")])
def test_the_file_has_lava_dls_layout(algo, neuron, tmp_path):
    policy = load_policy(RESULTS / algo)
    with h5py.File(export_netx(policy, tmp_path / "policy.net"), "r") as f:
        layers = f["layer"]
        assert layers["0"]["type"][0] == b"input"
        assert int(layers["0"]["shape"][0]) == 6 + policy.observation_config.human_features
        dense = [layers[str(i)] for i in range(1, len(layers))]
        assert all(g["type"][0] == b"dense" for g in dense)
        for g in dense:
            w = g["weight"][()]
            assert w.shape == (int(g["outFeatures"][()]), int(g["inFeatures"][()]))
            assert np.issubdtype(w.dtype, np.integer) and w.min() >= -256 and w.max() <= 254
            assert np.all(w % 2 == 0)  # lava-dl's descaled 8-bit weights
            assert g["neuron"]["type"][()] == neuron
        hidden = dense[0]["neuron"]
        if neuron == b"CUBA":
            assert {"iDecay", "vDecay", "vThMant", "refDelay", "gradedSpike"} <= set(hidden)
        else:
            assert hidden["activation"][()] == b"relu"
            # the bias is the host's to inject, never netx's (which adds it before the input)
            assert all("bias" not in g and g["sigma_bias"].shape == (int(g["outFeatures"][()]),)
                       for g in dense)
        readout = f["readout"]  # the host's: exact weights, lava-dl's mantissas and exponent
        out = policy.mlp_extractor.san.blocks[-1]
        np.testing.assert_array_equal(readout["weight"][()],
                                      out.synapse.quantized_weight().detach().numpy())
        assert int(readout["weight_exp"][()]) == -3
        np.testing.assert_array_equal(readout["weight_mant"][()] / 64 * 2.0**-3,
                                      readout["weight"][()])
        host = load_netx(f.filename).meta["host"]
        assert host["skip_layers"] == (1 if neuron == b"SDNN" else 2)


def test_a_fixed_point_policy_has_biases_on_lavas_grid(tmp_path):
    """``snn_config.fixed_point``: the sigma biases are multiples of 2^-18, so Lava's integer
    sigma state holds them exactly; the simulator still reproduces the policy."""
    policy = load_policy(RESULTS / "spiking-ppo-sd")
    policy.features_extractor.snn_config = replace(policy.features_extractor.snn_config,
                                                   fixed_point=True)
    for block in (*policy.features_extractor.sfe.blocks, *policy.mlp_extractor.san.blocks):
        if hasattr(block, "fixed_point"):
            block.fixed_point = True
    obs = recorded(policy, episodes=2)
    net = load_netx(export_netx(policy, tmp_path / "policy.net"))
    assert net.meta["fixed_point"] is True
    for layer in net.layers:
        grid = layer.bias.astype(np.float64) * 2**18
        np.testing.assert_array_equal(grid, np.rint(grid))
    means, _ = run_netx(net, obs)
    np.testing.assert_array_equal(means, policy_means(policy, obs))


def test_bad_models_formats_and_existing_files_are_one_line_errors(tmp_path, capsys):
    out = tmp_path / "policy.net"
    for model in (str(RESULTS / "si-ppo"), str(RESULTS / "sarl"), "orca"):
        with pytest.raises(SystemExit) as exit_:
            main(["export", "--model", model, "--format", "netx", "--out", str(out)])
        assert exit_.value.code == 2
        err = capsys.readouterr().err
        assert "has no netx export" in err and "spiking-ppo-sd, spiking-ppo-cuba" in err
    with pytest.raises(SystemExit) as exit_:
        main(["export", "--model", str(RESULTS / "spiking-ppo-sd"), "--format", "onnx",
              "--out", str(out)])
    assert exit_.value.code == 2
    out.write_text("keep me")
    with pytest.raises(SystemExit):
        main(["export", "--model", str(RESULTS / "spiking-ppo-sd"), "--format", "netx",
              "--out", str(out)])
    assert out.read_text() == "keep me" and "--force" in capsys.readouterr().err
    assert main(["export", "--model", str(RESULTS / "spiking-ppo-sd"), "--format", "netx",
                 "--out", str(out), "--force"]) == 0
    assert load_netx(out).meta["algo"] == "spiking-ppo-sd"


def test_a_file_that_is_not_netx_is_refused(tmp_path):
    path = tmp_path / "bad.net"
    path.write_bytes(b"not hdf5")
    with pytest.raises(ValueError, match="is not an HDF5 file"):
        load_netx(path)
    old = export_netx(load_policy(RESULTS / "spiking-ppo-cuba"), tmp_path / "old.net")
    with h5py.File(old, "r+") as f:
        meta = f["sinrl"][()].decode().replace("sinrl-netx-v2", "sinrl-netx-v1")
        del f["sinrl"]
        f.create_dataset("sinrl", data=meta)
    with pytest.raises(ValueError, match="'sinrl-netx-v1' file; this sinrl reads"):
        load_netx(old)


def test_export_netx_refuses_a_policy_without_a_spiking_path_saying_why(tmp_path):
    with pytest.raises(ValueError, match="needs a policy with a spiking path"):
        export_netx(load_policy(RESULTS / "si-ppo"), tmp_path / "x.net")
    assert not (tmp_path / "x.net").exists()
