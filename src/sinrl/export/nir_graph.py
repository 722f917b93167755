"""The CUBA spiking path as a NIR graph (``nir`` 1.x) that snnTorch's and Norse's own
``from_nir`` import, the host's readout of its output, and a plain-numpy interpreter.

The graph is ``Input -> (Affine -> CubaLIF) x 4 -> Output``: the four spiking layers, their
spikes out. NIR describes neurons as continuous-time ODEs; lava-dl's CUBA neuron is a
discrete fixed-point update per time bin. The mapping (forward Euler, the discretisation
NIR's CubaLIF documentation uses, with the time step snnTorch's importer assumes,
``dt = 1e-4``; Norse takes ``dt`` as an argument, the graph's metadata states it):

* lava-dl ``u[t] = (1 - a_I) u[t-1] + x[t]``, ``v[t] = (1 - a_V) v[t-1] + u[t]`` with
  ``a = iDecay / 4096``, ``vDecay / 4096``;
* NIR ``tau_syn dI/dt = -I + w_in x``, ``tau_mem dv/dt = (v_leak - v) + r I``, Euler step
  ``dt``: the same update with ``tau_syn = dt / a_I``, ``tau_mem = dt / a_V``,
  ``w_in = 1 / a_I``, ``r = 1 / a_V``, ``v_leak = 0``; threshold ``vThMant / 64 + 1.01 /
  4096`` (lava-dl fires at ``v >= threshold + 0.01 / 4096``; see :data:`EPS`), reset to
  ``v_reset = 0``.

Left out, because neither importer maps them (snnTorch 1.0 and Norse 1.1 take ``Affine``,
``Linear``, ``LIF``, ``CubaLIF``, ``IF``): lava-dl's one-bin output delay per layer, which in a
feed-forward chain only shifts the output by ``delay`` bins (the host reads bins
``[0, n_valid)`` instead of ``[delay, delay + n_valid)``), and the non-spiking readout
(NIR's ``CubaLI``), which the host computes from the output spikes with the parameters in
the graph's metadata, in lava-dl's fixed point (:func:`readout`), as it does for the netx
file.

What the graph does not carry is lava-dl's fixed point: states truncated to 1/4096 every
bin. A float simulation of the four layers can fire where the fixed point does not when a
voltage lands within rounding of the threshold; the error is measured in
``tests/export/test_nir.py`` and by ``tools/check_consumers.sh``, and stated in
``docs/deploy.md``. NIR has no sigma-delta
primitive, so Spiking-PPO-SD cannot be written as NIR.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import nir
import numpy as np
import torch

from sinrl.export.netx import Layer, input_bins, input_width, leaky_readout
from sinrl.files import replacing
from sinrl.snn.blocks import Synapse
from sinrl.snn.quantize import STATE_SCALE

#: lava-dl fires at ``v >= threshold + 0.01 / 4096``; the graph's float neurons fire one
#: fixed-point unit later, because the fixed point truncates every state toward zero and a
#: float voltage runs ahead of it (on 200 recorded observations of the kept CUBA policy: 98 %
#: of the inferences equal to the policy's with the unit, 96 % without)
EPS = 0.01 / STATE_SCALE + 1.0 / STATE_SCALE
#: the time step of one bin: the one snnTorch's ``import_from_nir`` assumes
DT = 1e-4


def _weight(synapse: Synapse) -> np.ndarray:
    with torch.no_grad():
        return synapse.quantized_weight().numpy().astype(np.float64)


def _cuba(n: int, i_decay: int, v_decay: int, threshold: float) -> nir.CubaLIF:
    a_i, a_v = max(i_decay, 1) / STATE_SCALE, max(v_decay, 1) / STATE_SCALE
    return nir.CubaLIF(tau_syn=np.full(n, DT / a_i), tau_mem=np.full(n, DT / a_v),
                       r=np.full(n, 1.0 / a_v), v_leak=np.zeros(n),
                       v_threshold=np.full(n, threshold + EPS), v_reset=np.zeros(n),
                       w_in=np.full(n, 1.0 / a_i))


def to_nir(policy) -> nir.NIRGraph:
    """The CUBA policy's spiking layers as a NIR graph (``input`` ... ``output``), the
    readout in its metadata."""
    config = getattr(getattr(policy, "features_extractor", None), "snn_config", None)
    if config is None:
        raise ValueError(f"NIR export needs a spiking policy with CUBA neurons, got "
                         f"{type(policy).__name__}")
    if config.neuron == "sd":
        raise ValueError("NIR has no sigma-delta primitive: export this sigma-delta policy "
                         "with --format netx")
    *hidden, out = [*policy.features_extractor.sfe.blocks, *policy.mlp_extractor.san.blocks]
    if any(block.neuron.graded_spike for block in hidden):
        raise ValueError("NIR's CubaLIF emits binary spikes; this policy's CUBA neurons emit "
                         "graded spikes (snn_config.graded_spike): export it with --format "
                         "netx, whose neurons carry graded spikes (docs/deploy.md)")
    obs = policy.features_extractor.obs_config
    nodes: dict[str, nir.NIRNode] = {"input": nir.Input(input_type={"input": np.array(
        [input_width(obs)])})}
    edges, previous = [], "input"
    for i, block in enumerate(hidden):
        w = _weight(block.synapse)
        n = w.shape[0]
        nodes[f"affine_{i}"] = nir.Affine(weight=w, bias=np.zeros(n))
        nodes[f"cuba_{i}"] = _cuba(n, block.neuron.current_decay, block.neuron.voltage_decay,
                                   block.neuron.threshold)
        edges += [(previous, f"affine_{i}"), (f"affine_{i}", f"cuba_{i}")]
        previous = f"cuba_{i}"
    nodes["output"] = nir.Output(output_type={"output": np.array([w.shape[0]])})
    edges.append((previous, "output"))
    bias = out.bias.detach().numpy().astype(np.float64) if out.bias is not None \
        else np.zeros(out.synapse.out_features)
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata={
        "dt": DT, "source": "sinrl", "algo": getattr(policy, "spec", {}).get("algo", ""),
        "obs_config": _json_safe(vars(obs)), "policy_sha256": policy.spec.get("sha256", ""),
        "readout_weight": _weight(out.synapse), "readout_bias": bias,
        "readout_current_decay": int(out.current_decay),
        "readout_voltage_decay": int(out.voltage_decay),
        "decoding": "the host's readout of the output spikes (a non-spiking CUBA neuron: "
                    "u = (1 - a_I) u + W s, v = (1 - a_V) v + u, plus the bias), averaged "
                    "over bins [0, valid humans); no delays"})


def _json_safe(d: dict) -> dict:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}


def export_nir(policy, path: str | Path, force: bool = False) -> Path:
    """Write the CUBA policy's graph with ``nir.write`` (an existing file needs ``force``)."""
    path = Path(path)
    if path.exists() and not force:
        raise ValueError(f"{path} exists; pass --force to overwrite it")
    graph = to_nir(policy)
    with replacing(path) as tmp:
        nir.write(str(tmp), graph)
    return path


def _order(graph: nir.NIRGraph) -> list[str]:
    """The nodes from ``input`` to ``output`` (the exported graph is a chain)."""
    following = dict(graph.edges)
    order, node = ["input"], "input"
    while node in following:
        node = following[node]
        order.append(node)
    return order


def _json_value(value: Any) -> Any:
    """A metadata value as written: NIR's HDF5 turns a list into an array (an empty one
    into floats) and strings into bytes."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list):
        return [_json_value(v) for v in value]
    return value.decode() if isinstance(value, bytes) else value


def nir_input(graph: nir.NIRGraph, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The graph's input ``(T, B, R + F)`` for observations ``(B, D)`` (no delay bins) and
    the valid humans ``(B,)``."""
    obs_config = {k: _json_value(v) for k, v in graph.metadata["obs_config"].items()}
    x, n_valid, _ = input_bins({**graph.metadata, "obs_config": obs_config, "delay": 0}, obs)
    return x, n_valid


def readout(graph: nir.NIRGraph, spikes: np.ndarray, n_valid: np.ndarray) -> np.ndarray:
    """The host's readout of the output spikes ``(T, B, F)`` in lava-dl's fixed point, as
    the policy computes it: action means ``(B, 2)`` (equal to the policy's wherever the
    spikes are)."""
    meta = graph.metadata
    layer = Layer(weight=np.asarray(meta["readout_weight"], np.float32),
                  bias=np.asarray(meta["readout_bias"], np.float32), v_th_mant=(1 << 18) - 1,
                  i_decay=int(meta["readout_current_decay"]),
                  v_decay=int(meta["readout_voltage_decay"]), readout=True)
    return leaky_readout(layer, spikes, n_valid, 0)[0]


def run_nir(graph: nir.NIRGraph, obs: np.ndarray) -> np.ndarray:
    """Interpret the graph in float64, forward Euler with the graph's ``dt``, on
    observations ``(B, D)``; returns the action means ``(B, 2)`` (the host's readout)."""
    x, n_valid = nir_input(graph, obs)
    dt = float(graph.metadata["dt"])
    order = _order(graph)[1:-1]
    state: dict[str, dict[str, np.ndarray]] = {}
    outputs = []
    for t in range(x.shape[0]):
        signal = x[t].astype(np.float64)
        for name in order:
            signal = _step(graph.nodes[name], signal, state.setdefault(name, {}), dt)
        outputs.append(signal)
    return readout(graph, np.stack(outputs), n_valid)


def _step(node: nir.NIRNode, x: np.ndarray, s: dict[str, np.ndarray], dt: float
          ) -> np.ndarray:
    """One time bin of one node; ``s`` holds its state."""
    if isinstance(node, nir.Affine):
        return x @ node.weight.T + node.bias
    if isinstance(node, nir.CubaLIF):
        i = s.get("i", np.zeros_like(x))
        v = s.get("v", np.zeros_like(x))
        i = i + dt * (-i + node.w_in * x) / node.tau_syn
        v = v + dt * (node.v_leak - v + node.r * i) / node.tau_mem
        s["i"] = i
        fired = v >= node.v_threshold
        s["v"] = np.where(fired, node.v_reset, v)
        return fired.astype(np.float64)
    raise ValueError(f"node type {type(node).__name__} is not part of an exported graph")
