"""The chip part of a sinrl netx file in Lava, served to a closed loop over a pipe.

    python lava_bridge.py POLICY.NET COPIES STEPS   (in the Lava environment; closed_loop.py
                                                     starts it)

Builds ``COPIES`` copies of the file's chip layers side by side (block-diagonal weights, the
neurons' parameters shared) as one ``netx.hdf5.Network``, so that one Lava run of ``STEPS``
steps answers the inferences of ``COPIES`` environments at once, each copy from zero states.
Then, until its input closes: reads the host's stream ``(COPIES, T, F)`` int64 (``T <=
STEPS``; numpy's ``.npy`` format) from stdin, runs it, and writes every chip layer's output
``(COPIES, STEPS, F_layer)`` to stdout, one ``.npy`` array per layer. Lava's own output goes
to stderr. The layers run as in ``lava_netx.py`` (graded CUBA: its :class:`GradedLIF`; SD:
each layer's ``sigma_bias`` injected on the step its first input arrives).
"""

import json
import os
import sys
import tempfile

# the pipe back to the loop, kept aside before Lava's imports print to stdout
PROTOCOL = os.fdopen(os.dup(1), "wb")
os.dup2(2, 1)

import h5py  # noqa: E402
import numpy as np  # noqa: E402
from lava.magma.core.run_conditions import RunSteps  # noqa: E402
from lava.magma.core.run_configs import Loihi2SimCfg  # noqa: E402
from lava.proc import io  # noqa: E402
from lava_netx import SIGMA_SCALE, STATES, graded_neuron_params, netx  # noqa: E402
from npy_pipe import receive, send  # noqa: E402


def tiled_file(source: str, copies: int, target: str) -> dict:
    """``target``: ``source`` with every layer's shape, weights and biases repeated
    ``copies`` times (block-diagonal); returns the file's ``/sinrl`` metadata."""
    with h5py.File(source, "r") as f, h5py.File(target, "w") as g:
        meta = json.loads(f["sinrl"][()])
        f.copy("sinrl", g)
        for name in f["layer"]:
            src, dst = f["layer"][name], g.create_group(f"layer/{name}")
            for key in src:
                if key == "neuron":
                    src.copy("neuron", dst)
                    continue
                value = src[key][()]
                if key == "weight":
                    value = np.kron(np.eye(copies, dtype=value.dtype), value)
                elif key in ("shape",):
                    value = np.asarray(value) * copies
                elif key in ("inFeatures", "outFeatures"):
                    value = int(value) * copies
                elif key == "sigma_bias":
                    value = np.tile(value, copies)
                dst.create_dataset(key, data=value)
    return meta


def main() -> None:
    path, copies, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    protocol = PROTOCOL
    requests = sys.stdin.buffer
    folder = tempfile.TemporaryDirectory()  # the tiled file, removed when the bridge ends
    target = os.path.join(folder.name, "tiled.net")
    meta = tiled_file(path, copies, target)
    host = meta["host"]
    with h5py.File(target, "r") as f:
        biases = [np.asarray(f["layer"][str(i)]["sigma_bias"], np.float64)
                  for i in range(host["skip_layers"], len(f["layer"]))
                  if "sigma_bias" in f["layer"][str(i)]]
    netx.hdf5.Network.get_neuron_params = graded_neuron_params(
        netx.hdf5.Network.get_neuron_params)
    net = netx.hdf5.Network(net_config=target, skip_layers=host["skip_layers"])
    width = net.inp.shape[0] // copies
    source = io.source.RingBuffer(data=np.zeros((width * copies, steps), np.int64))
    source.s_out.connect(net.inp)
    for k, (layer, bias) in enumerate(zip(net.layers, biases, strict=False)):  # CUBA: none
        inject = np.zeros((len(bias), steps), np.int64)
        inject[:, k + 1] = np.rint(bias * SIGMA_SCALE)
        bias_source = io.source.RingBuffer(data=inject)
        bias_source.s_out.connect(layer.neuron.a_in)
    sinks = []
    for layer in net.layers:
        sink = io.sink.RingBuffer(shape=layer.out.shape, buffer=steps)
        layer.out.connect(sink.a_in)
        sinks.append(sink)
    config = Loihi2SimCfg(select_tag="fixed_pt")
    # one run on the zero stream starts the runtime (a Var is set only in a running one);
    # the states are reset after it as after every run
    net.run(condition=RunSteps(num_steps=steps), run_cfg=config)
    reset(net, meta)
    while True:
        try:
            stream = receive(requests)  # (copies, T, F)
        except ValueError:  # the loop closed its end
            break
        data = np.zeros((copies, steps, width), np.int64)
        data[:, :stream.shape[1]] = stream
        source.data.set(data.transpose(0, 2, 1).reshape(copies * width, steps))
        net.run(condition=RunSteps(num_steps=steps), run_cfg=config)
        for sink in sinks:
            out = sink.data.get().T.reshape(steps, copies, -1).transpose(1, 0, 2)
            send(protocol, out.astype(np.int64))
        reset(net, meta)
    net.stop()


def reset(net, meta: dict) -> None:
    """Every neuron's state and every synapse's buffer back to zero (the next inference)."""
    for layer in net.layers:
        for name in STATES[meta["neuron"]]:
            var = getattr(layer.neuron, name)
            var.set(np.zeros(var.shape))
        layer.synapse.a_buff.set(np.zeros(layer.synapse.a_buff.shape))


if __name__ == "__main__":
    main()
