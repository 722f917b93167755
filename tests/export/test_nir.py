"""NIR export of Spiking-PPO-CUBA: written with nir.write, read with nir.read, interpreted
in plain numpy; Spiking-PPO-SD has no NIR form."""

from __future__ import annotations

from pathlib import Path

import nir
import numpy as np
import pytest

from sinrl import load_policy
from sinrl.export import export_nir, run_nir, to_nir
from tests.export.test_netx import policy_means, recorded

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
#: a Spiking-PPO-CUBA with binary spikes (the paper's network, December 16): NIR's CubaLIF
#: has no graded spike, so the graded default has no NIR form (docs/deploy.md)
BINARY_CUBA = Path(__file__).resolve().parent / "data" / "cuba_binary"
#: the kept binary-spike CUBA that navigates: a residual on the ORCA robot, whose observation
#: has the planner's action as an extra robot feature (a string list in the graph's metadata)
TRAINED_BINARY = (Path(__file__).resolve().parents[2] / "docs" / "experiments" / "navigation"
                  / "cuba_binary_res_safe_c6" / "seed_0")


@pytest.mark.parametrize("model", [BINARY_CUBA, TRAINED_BINARY], ids=["fixture", "trained"])
def test_the_read_graph_gives_the_policys_actions(model, tmp_path):
    policy = load_policy(model)
    graph = nir.read(str(export_nir(policy, tmp_path / "policy.nir")))
    kinds = [type(node).__name__ for node in graph.nodes.values()]
    # only nodes snnTorch's and Norse's importers map; the readout is the host's
    assert sorted(set(kinds)) == ["Affine", "CubaLIF", "Input", "Output"]
    assert kinds.count("CubaLIF") == 4 and graph.metadata["dt"] == 1e-4
    cuba = graph.nodes["cuba_0"]  # snnTorch's importer: r = tau_mem / dt, w_in dt / tau_syn = 1
    np.testing.assert_allclose(cuba.r, cuba.tau_mem / 1e-4)
    np.testing.assert_allclose(cuba.w_in * 1e-4 / cuba.tau_syn, 1.0)
    obs = recorded(policy)
    error = np.abs(run_nir(graph, obs) - policy_means(policy, obs))
    # float64 Euler vs lava-dl's states truncated to 1/4096 every bin (docs/deploy.md): the
    # host's fixed-point readout makes most inferences exact; a spike that fires in one and
    # not the other moves an action by ~0.02 (measured: 98 % exact, mean 1e-4, max 0.017)
    assert np.mean(error.max(1) == 0.0) > 0.8
    assert error.mean() < 2e-3 and error.max() < 0.1


def test_sd_has_no_nir_form():
    with pytest.raises(ValueError, match="NIR has no sigma-delta primitive"):
        to_nir(load_policy(RESULTS / "spiking-ppo-sd"))


def test_graded_spikes_have_no_nir_form():
    policy = load_policy(BINARY_CUBA)
    for block in policy.features_extractor.sfe.blocks:
        block.neuron.graded_spike = True
    with pytest.raises(ValueError, match="binary spikes.*--format netx"):
        to_nir(policy)
