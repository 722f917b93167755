"""Run the chip part of a sinrl netx file in Lava's fixed-point CPU simulation.

    python lava_netx.py DIR [COUNT]      (in an environment with lava-dl 0.6 / lava-nc 0.10)

Reads ``DIR/policy.net`` and the host's stream in ``DIR/reference.npz`` (written by
``record.py``), builds the network with ``lava.lib.dl.netx.hdf5.Network`` as
``docs/deploy.md`` describes it (``skip_layers`` and ``input_message_bits`` from the file's
``/sinrl`` metadata; SD: each layer's ``sigma_bias`` injected once into its neuron when its
first input arrives), runs every inference from zero states under
``Loihi2SimCfg(select_tag="fixed_pt")`` and writes each chip layer's output per step to
``DIR/lava.npz``. It imports nothing of sinrl: ``compare.py`` decodes and compares.

Graded-spike CUBA (lava-dl's ``graded_spike``, the file's ``gradedSpike``): netx builds every
CUBA layer as Lava's ``LIF``, whose spikes are binary. Here such a layer is a
:class:`GradedLIF` instead, with its own fixed-point process model: it sends its voltage
(24-bit, in 1/4096) where it fires, and its synapses carry those messages
(``num_message_bits = 24``); its input current grows by ``trunc(a / 64)`` of the dendritic
sum ``a`` of 8-bit weights times voltages (the binary LIF's ``a << 6`` read for messages
2^12 larger), the same integers lava-dl's fixed point computes. Loihi's 16-bit dendritic
accumulator would not hold these sums; a Loihi 2 runs this neuron as a microcoded graded
neuron (docs/deploy.md).
"""

import json
import sys
import time

import h5py
import numpy as np
from lava.lib.dl import netx
from lava.magma.core.decorator import implements, requires, tag
from lava.magma.core.model.py.ports import PyInPort, PyOutPort
from lava.magma.core.model.py.type import LavaPyType
from lava.magma.core.resources import CPU
from lava.magma.core.run_conditions import RunSteps
from lava.magma.core.run_configs import Loihi2SimCfg
from lava.magma.core.sync.protocols.loihi_protocol import LoihiProtocol
from lava.proc import io
from lava.proc.lif.models import AbstractPyLifModelFixed
from lava.proc.lif.process import LIF

GRADED_BITS = 24


class GradedLIF(LIF):
    """lava-dl's graded-spike CUBA neuron: where it fires it sends its voltage, not 1."""


def _trunc_shift(x: np.ndarray, bits: int) -> np.ndarray:
    """``x / 2**bits`` rounded toward zero (Loihi's decay arithmetic), int64."""
    x = x.astype(np.int64)
    return np.sign(x) * np.right_shift(np.abs(x), bits)


@implements(proc=GradedLIF, protocol=LoihiProtocol)
@requires(CPU)
@tag("fixed_pt")
class PyGradedLifModel(AbstractPyLifModelFixed):
    """Fixed point as Lava's bit-accurate LIF (decays ``4096 - du - 1`` and ``4096 - dv``
    truncated toward zero, threshold ``vth << 6``, reset to 0), with graded input and
    output: see the module docstring."""

    a_in: PyInPort = LavaPyType(PyInPort.VEC_DENSE, np.int32, precision=32)
    s_out: PyOutPort = LavaPyType(PyOutPort.VEC_DENSE, np.int32, precision=GRADED_BITS)
    vth: int = LavaPyType(int, np.int32, precision=17)

    def scale_threshold(self) -> None:
        self.effective_vth = np.left_shift(self.vth, self.vth_shift)
        self.isthrscaled = True

    def spiking_activation(self) -> np.ndarray:
        return self.v > self.effective_vth

    def subthr_dynamics(self, activation_in: np.ndarray) -> None:
        keep_u = self.decay_unity - (self.du + self.ds_offset)
        keep_v = self.decay_unity - (self.dv + self.dm_offset)
        u = _trunc_shift(self.u * np.int64(keep_u), self.decay_shift) + _trunc_shift(
            activation_in, 6)
        self.u[:] = u
        self.v[:] = _trunc_shift(self.v * np.int64(keep_v), self.decay_shift) + u + \
            self.effective_bias

    def run_spk(self) -> None:
        a_in = self.a_in.recv()
        self.scale_bias()
        if not self.isthrscaled:
            self.scale_threshold()
        self.subthr_dynamics(a_in)
        fired = self.spiking_activation()
        out = np.where(fired, self.v, 0).astype(np.int32)
        self.v[fired] = 0
        self.s_out.send(out)


def graded_neuron_params(plain):
    """netx's ``get_neuron_params`` with :class:`GradedLIF` for a graded-spike CUBA layer."""

    def params(neuron_config, *args, **kwargs):
        out = plain(neuron_config, *args, **kwargs)
        if neuron_config["type"] == "CUBA" and "gradedSpike" in neuron_config.keys() and \
                bool(neuron_config["gradedSpike"].f[()]):  # a NetDict of a dataset
            out = {**out, "neuron_proc": GradedLIF, "num_message_bits": GRADED_BITS}
        return out

    return staticmethod(params)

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
    netx.hdf5.Network.get_neuron_params = graded_neuron_params(
        netx.hdf5.Network.get_neuron_params)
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
