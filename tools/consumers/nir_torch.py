"""Run a sinrl NIR graph with snnTorch's and Norse's own importers.

    python nir_torch.py DIR snntorch|norse     (in an environment with snntorch / norse)

Reads ``DIR/policy.nir`` with ``nir.read``, builds the network with
``snntorch.import_nir.import_from_nir`` or ``norse.torch.from_nir(graph, dt=graph's dt)``,
runs the recorded input bins of ``DIR/reference.npz`` (all inferences as one batch, one call
per time bin, from zero states) and writes the output spikes ``(T, B, F)`` to
``DIR/<consumer>.npz``. It imports nothing of sinrl: ``compare.py`` decodes and compares.
"""

import sys
import time

import nir
import numpy as np
import torch


def build(graph: nir.NIRGraph, consumer: str):
    if consumer == "snntorch":
        from snntorch.import_nir import import_from_nir
        return import_from_nir(graph)
    import norse.torch
    return norse.torch.from_nir(graph, dt=float(graph.metadata["dt"]))


def main() -> None:
    folder, consumer = sys.argv[1], sys.argv[2]
    graph = nir.read(f"{folder}/policy.nir")
    x = torch.tensor(np.load(f"{folder}/reference.npz")["inputs"], dtype=torch.float32)
    net = build(graph, consumer)
    start, spikes, state = time.time(), [], None
    with torch.no_grad():
        for t in range(x.shape[1]):  # (B, T, F): one call per time bin
            if consumer == "snntorch":
                out = net(x[:, t])
                out = out[0] if isinstance(out, tuple) else out
            else:
                out, state = net(x[:, t], state)
            spikes.append(out.numpy())
    np.savez(f"{folder}/{consumer}.npz", spikes=np.stack(spikes))
    print(f"{consumer}: {x.shape[0]} inferences in {time.time() - start:.1f} s")


if __name__ == "__main__":
    main()
