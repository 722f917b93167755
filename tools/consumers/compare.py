"""Decode a consumer's recorded chip outputs and compare them with the policy.

    python tools/consumers/compare.py DIR [lava|snntorch|norse]

``lava``: ``DIR/lava.npz`` (``lava_netx.py``), each chip layer's output per step; the host
decodes the last layer as :func:`sinrl.export.netx.decode` does and counts every layer's
events over the processed bins. Prints one line: the largest action-mean difference from
the policy's and the largest per-layer event-count difference (relative, over all
inferences).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from sinrl.export.netx import decode, host_input, load_netx
from sinrl.snn.quantize import STATE_SCALE


def lava(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """Action means ``(B, 2)`` and event counts ``(B, L)`` of Lava's run."""
    net = load_netx(folder / "policy.net")
    ref = np.load(folder / "reference.npz")
    saved = np.load(folder / "lava.npz")
    chip = [saved[f"arr_{k}"] for k in range(len(saved.files) - 1)]
    b, t = len(chip[0]), ref["inputs"].shape[1]
    host, n_valid, processed = host_input(net, ref["observations"])  # the recorded layout
    host, n_valid, processed = [h[:, :b] for h in host], n_valid[:b], processed[:b]
    outputs = []
    for k, o in enumerate(chip):  # SD: one step of latency per dense layer; CUBA's own
        offset = k + 1 if net.neuron == "sd" else 0  # one-bin delay is the chip's latency
        seg = o[:, offset: offset + t].astype(np.float32)
        outputs.append((seg / STATE_SCALE if net.neuron == "sd" else seg).transpose(1, 0, 2))
    means, values = decode(net, outputs[-1], n_valid)
    every = [*host, *outputs, values]
    steps = np.arange(t)[:, None] < processed[None, :]
    events = np.stack([((o != 0) & steps[:, :, None]).sum((0, 2)) for o in every], 1)
    return means, events


def main() -> None:
    folder, consumer = Path(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else "lava"
    ref = np.load(folder / "reference.npz")
    means, events = {"lava": lava}[consumer](folder)
    b = len(means)
    diff = np.abs(means - ref["means"][:b]).max()
    counts = np.abs(events - ref["events"][:b]).sum(0) / np.maximum(ref["events"][:b].sum(0), 1)
    print(f"{consumer} {ref['neuron']}: {b} inferences, action means within {diff:.2e}, "
          f"event counts within {100 * counts.max():.3f} % (per layer: "
          f"{', '.join(f'{100 * c:.3f}' for c in counts)} %)")


if __name__ == "__main__":
    main()
