"""Export a spiking policy for the external consumers and record what they must reproduce.

    python tools/consumers/record.py MODEL OUT_DIR [--observations 200]

Writes ``OUT_DIR/policy.net`` (lava-dl netx), ``OUT_DIR/policy.nir`` (CUBA only) and
``OUT_DIR/reference.npz``: the recorded observations, the network's input bins
(``inputs (B, T, 6 + F)``: bin ``t`` = the robot on the ``t``-th closest human, as
:func:`sinrl.export.netx.input_bins` lays it out), what the host streams to the chip
(``stream (B, T, F)`` integers, :func:`sinrl.export.netx.host_input`: SD's input delta events
in units of 1/4096, CUBA's first-layer spikes), the valid humans, the bins to run, the
policy's action means ``(B, 2)`` and its events per layer ``(B, L)``. The consumers' scripts
(``tools/consumers/*.py``) read nothing but these files, in their own environments.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from sinrl import load_policy
from sinrl.eval.evaluate import recorded_observations
from sinrl.export import export_netx, export_nir, load_netx, run_netx
from sinrl.export.netx import host_input, input_bins, to_chip
from sinrl.policies.counting import spiking_counts
from sinrl.snn.blocks import frozen_weights


def observations(policy, count: int) -> np.ndarray:
    """``count`` observations the policy acted on, from circle crossing and random."""
    obs = recorded_observations(policy, max(2, count // 40))
    pick = np.random.default_rng(0).choice(len(obs), min(count, len(obs)), replace=False)
    return obs[np.sort(pick)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("out", type=Path)
    parser.add_argument("--observations", type=int, default=200)
    args = parser.parse_args()
    policy = load_policy(args.model)
    args.out.mkdir(parents=True, exist_ok=True)
    net = load_netx(export_netx(policy, args.out / "policy.net", force=True))
    if policy.spec["algo"] == "spiking-ppo-cuba" and not net.layers[0].graded:
        export_nir(policy, args.out / "policy.nir", force=True)  # NIR spikes are binary
    obs = observations(policy, args.observations)
    with torch.no_grad(), frozen_weights(policy):
        means = policy.get_distribution(torch.as_tensor(obs)).distribution.mean.numpy()
    events = spiking_counts(policy, obs).events.sum(-1).numpy()
    sim_means, sim_events = run_netx(net, obs)
    assert np.array_equal(sim_means, means) and np.array_equal(sim_events, events)
    x, n_valid, processed = input_bins(net.meta, obs)
    np.savez(args.out / "reference.npz", observations=obs, inputs=x.transpose(1, 0, 2),
             stream=to_chip(net, host_input(net, obs)[0][-1]),
             n_valid=n_valid, processed=processed, means=means, events=events,
             neuron=net.neuron, delay=int(net.meta["delay"]))
    print(f"{args.out}: {len(obs)} observations, {policy.spec['algo']}, events per layer "
          f"{events.mean(0).round(1).tolist()}")


if __name__ == "__main__":
    main()
