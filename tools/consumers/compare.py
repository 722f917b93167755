"""Decode a consumer's recorded chip outputs and compare them with the policy.

    python tools/consumers/compare.py DIR [lava|snntorch|norse]

``lava``: ``DIR/lava.npz`` (``lava_netx.py``), each chip layer's output per step; the host
decodes the last layer as :func:`sinrl.export.netx.decode` does and counts every layer's
events over the processed bins. ``snntorch`` / ``norse``: ``DIR/<consumer>.npz``
(``nir_torch.py``), the graph's output spikes; the host's readout
(:func:`sinrl.export.nir_graph.readout`) decodes them. Prints one line: the largest and the
mean action-mean difference from the policy's, and (Lava) the largest per-layer event-count
difference (relative, over all inferences).
"""

from __future__ import annotations

import sys
from pathlib import Path

import nir
import numpy as np

from sinrl.export.netx import decode, event_counts, from_chip, host_input, load_netx
from sinrl.export.nir_graph import nir_input, readout, run_nir


def lava(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """Action means ``(B, 2)`` and event counts ``(B, L)`` of Lava's run."""
    net = load_netx(folder / "policy.net")
    ref = np.load(folder / "reference.npz")
    saved = np.load(folder / "lava.npz")
    chip = [saved[f"arr_{k}"] for k in range(len(saved.files) - 1)]
    b, t = len(chip[0]), ref["inputs"].shape[1]
    host, n_valid, processed = host_input(net, ref["observations"])  # the recorded layout
    host, n_valid, processed = [h[:, :b] for h in host], n_valid[:b], processed[:b]
    outputs = from_chip(net, chip, t)
    means, values = decode(net, outputs[-1], n_valid)
    return means, event_counts([*host, *outputs, values], processed)


def torch_consumer(folder: Path, consumer: str) -> np.ndarray:
    """Action means ``(B, 2)`` of snnTorch's or Norse's run of the NIR graph."""
    graph = nir.read(str(folder / "policy.nir"))
    ref = np.load(folder / "reference.npz")
    _, n_valid = nir_input(graph, ref["observations"])
    spikes = np.load(folder / f"{consumer}.npz")["spikes"].astype(np.float64)
    return readout(graph, spikes, n_valid)


def main() -> None:
    folder, consumer = Path(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else "lava"
    ref = np.load(folder / "reference.npz")
    file_semantics = ""
    if consumer == "lava":
        means, events = lava(folder)
    else:
        means, events = torch_consumer(folder, consumer), None
        graph = nir.read(str(folder / "policy.nir"))  # the graph's own float semantics
        own = np.abs(means - run_nir(graph, ref["observations"])).max()
        file_semantics = f"; the graph's float semantics (run_nir) within {own:.1e}"
    b = len(means)
    diff = np.abs(means - ref["means"][:b])
    line = (f"{consumer} {ref['neuron']}: {b} inferences, action means within "
            f"{diff.max():.2e} (mean {diff.mean():.1e}) of the policy's{file_semantics}")
    if events is not None:
        counts = np.abs(events - ref["events"][:b]).sum(0) / np.maximum(
            ref["events"][:b].sum(0), 1)
        line += (f", event counts within {100 * counts.max():.3f} % (per layer: "
                 f"{', '.join(f'{100 * c:.3f}' for c in counts)} %)")
    print(line)


if __name__ == "__main__":
    main()
