"""Run the chip part of a sinrl netx file in Lava's fixed-point CPU simulation.

    python lava_netx.py DIR [COUNT]      (in an environment with lava-dl 0.6 / lava-nc 0.10)

Reads ``DIR/policy.net`` and the host's stream in ``DIR/reference.npz`` (written by
``record.py``), builds the network with ``lava.lib.dl.netx.hdf5.Network`` as
``docs/deploy.md`` describes it (``skip_layers`` and ``input_message_bits`` from the file's
``/sinrl`` metadata; SD: each layer's ``sigma_bias`` injected once into its neuron when its
first input arrives), runs every inference from zero states under
``Loihi2SimCfg(select_tag="fixed_pt")`` and writes each chip layer's output per step to
``DIR/lava.npz``. It imports nothing of sinrl: ``compare.py`` decodes and compares.
"""

import json
import sys
import time

import h5py
import numpy as np
from lava.lib.dl import netx
from lava.magma.core.run_conditions import RunSteps
from lava.magma.core.run_configs import Loihi2SimCfg
from lava.proc import io

#: Lava's sigma-delta state: 1/64 (weights) x 1/4096 (events)
SIGMA_SCALE = 2**18
STATES = {"sd": ("sigma", "act", "residue", "error"), "cuba": ("u", "v")}


def main() -> None:
    folder = sys.argv[1]
    ref = np.load(f"{folder}/reference.npz")
    count = int(sys.argv[2]) if len(sys.argv) > 2 else len(ref["stream"])
    stream = ref["stream"][:count]  # (B, T, F) integers: what the host streams
    with h5py.File(f"{folder}/policy.net", "r") as f:
        meta = json.loads(f["sinrl"][()])
        host = meta["host"]
        biases = [np.asarray(f["layer"][str(i)]["sigma_bias"], np.float64)
                  for i in range(host["skip_layers"], len(f["layer"]))
                  if "sigma_bias" in f["layer"][str(i)]]
    net = netx.hdf5.Network(net_config=f"{folder}/policy.net", skip_layers=host["skip_layers"],
                            input_message_bits=host["input_message_bits"])
    b, t, features = stream.shape
    steps = t + len(net.layers) + 1  # the bins, then the chip's latency
    data = np.zeros((features, b * steps), np.int64)
    for i in range(b):
        data[:, i * steps: i * steps + t] = stream[i].T
    source = io.source.RingBuffer(data=data)
    source.s_out.connect(net.inp)
    for k, (layer, bias) in enumerate(zip(net.layers, biases, strict=False)):  # CUBA: none
        inject = np.zeros((len(bias), b * steps), np.int64)
        inject[:, np.arange(b) * steps + k + 1] = np.rint(bias * SIGMA_SCALE)[:, None]
        bias_source = io.source.RingBuffer(data=inject)  # the layer's first input step
        bias_source.s_out.connect(layer.neuron.a_in)
    sinks = []
    for layer in net.layers:
        sink = io.sink.RingBuffer(shape=layer.out.shape, buffer=b * steps)
        layer.out.connect(sink.a_in)
        sinks.append(sink)
    config = Loihi2SimCfg(select_tag="fixed_pt")
    start = time.time()
    for _ in range(b):  # one inference per run, from zero states
        net.run(condition=RunSteps(num_steps=steps), run_cfg=config)
        for layer in net.layers:
            for name in STATES[meta["neuron"]]:
                var = getattr(layer.neuron, name)
                var.set(np.zeros(var.shape))
            layer.synapse.a_buff.set(np.zeros(layer.synapse.a_buff.shape))
    outputs = [s.data.get().T.reshape(b, steps, -1) for s in sinks]
    net.stop()
    np.savez(f"{folder}/lava.npz", *outputs, steps=steps)
    print(f"lava: {b} inferences of {meta['algo']} in {time.time() - start:.0f} s")


if __name__ == "__main__":
    main()
