"""The deployed spiking path (SFE -> SAN) as a lava-dl ``netx`` HDF5 file, the host-side
pieces a deployment runs around it, and a plain-numpy reference simulator of the whole.

Layout (lava-dl 0.6's block ``export_hdf5`` conventions, read by
``lava.lib.dl.netx.hdf5.Network``; ``docs/deploy.md`` has the exact calls)::

    /layer/0/type, shape         b"input", (6 + F,)
    /layer/0/neuron/...          SD: the delta encoder of the 8-bit observation (SDNN,
                                 identity, vThMant): runs on the host
    /layer/<i>/type, shape       b"dense" (S10), (neurons,)
    /layer/<i>/inFeatures, outFeatures, weight   (out, in) 8-bit weights as lava-dl descales
                                 them (w * 64: even integers in [-256, 254])
    /layer/<i>/neuron/type       b"SDNN" (relu, vThMant = threshold * 64 floored) | b"CUBA"
                                 (iDecay, vDecay = round(4096 alpha), vThMant, refDelay,
                                 gradedSpike)
    /layer/<i>/sigma_bias        SD: the neuron's bias (float32), *not* netx's ``bias``:
                                 netx would add it from the first time step on, before the
                                 layer's input arrives (one step of latency per dense layer),
                                 and fire on it alone; the consumer adds it once to the sigma
                                 state when the layer's first input arrives (exactly, in
                                 Lava's units of 2^-18, for a ``fixed_point`` policy)
    /readout/...                 the readout, computed on the host from the last layer's
                                 events: weight (float32, its exact values; 8-bit mantissas
                                 with weight_exp, which netx cannot carry), bias, kind
                                 (b"sigma" | b"leaky": CUBA's non-spiking voltage with iDecay,
                                 vDecay)
    /sinrl                       JSON: the observation layout, the host's part (``skip_layers``
                                 and ``input_message_bits`` for netx), the decoding

The host encodes the input (:func:`host_input`: SD's delta encoder of the 8-bit observation;
CUBA's first layer, whose input currents are floats no chip message carries), the chip runs
the layers netx builds with ``skip_layers`` (:func:`chip_layers` simulates them with lava-dl's
arithmetic), and the host decodes the last layer's events into the action mean
(:func:`decode`). :func:`run_netx` runs the three: its actions and per-layer event counts equal
the policy's bit for bit (``tests/export/test_netx.py``); ``tools/check_consumers.sh`` runs
the chip part in Lava itself.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import torch

from sinrl.envs.observation import ObservationConfig, split_observation
from sinrl.files import replacing
from sinrl.policies.spiking import trim_padding
from sinrl.snn.blocks import SDDense, SDOutput, Synapse
from sinrl.snn.networks import stack_agents
from sinrl.snn.neurons import time_first
from sinrl.snn.quantize import STATE_SCALE, THRESHOLD_SCALE, WEIGHT_SCALE

FORMAT = "sinrl-netx-v2"


@dataclass(frozen=True)
class Layer:
    """What the simulator reads of one dense layer of a netx file, or of its readout."""

    weight: np.ndarray | None = None  # (out, in) float32: the policy's weights exactly
    bias: np.ndarray | None = None  # (out,) float32 (SD: the sigma bias; readouts: bias)
    v_th_mant: int = 0
    i_decay: int = 0
    v_decay: int = 0
    graded: bool = False
    readout: bool = False  # CUBA without threshold (lava-dl Affine)


@dataclass(frozen=True)
class NetxNetwork:
    """A loaded netx file: its input threshold (SD), its dense layers, its readout and the
    ``/sinrl`` metadata."""

    input_threshold: np.float32
    layers: list[Layer]
    readout: Layer
    meta: dict[str, Any]

    @property
    def neuron(self) -> str:
        return self.meta["neuron"]

    @property
    def host_layers(self) -> int:
        """Dense layers the host runs before the chip (CUBA: the first)."""
        return int(self.meta["host"]["dense_layers"])


def _blocks(policy) -> tuple[list, list]:
    sfe = getattr(getattr(policy, "features_extractor", None), "sfe", None)
    san = getattr(getattr(policy, "mlp_extractor", None), "san", None)
    if sfe is None or san is None:
        raise ValueError(f"netx export needs a policy with a spiking path (a spiking feature "
                         f"extractor and actor), got {type(policy).__name__}")
    return list(policy.features_extractor.sfe.blocks), list(policy.mlp_extractor.san.blocks)


def _weight(synapse: Synapse) -> np.ndarray:
    """lava-dl's descaled 8-bit weights: integers ``round(w * 32) * 2``."""
    with torch.no_grad():
        w = synapse.quantized_weight() / 2.0**synapse.weight_exponent
        return np.rint(w.numpy() * WEIGHT_SCALE).astype(np.int16)


def _dense(group: h5py.Group, synapse: Synapse, neuron: dict[str, Any]) -> None:
    group.create_dataset("type", (1,), "S10", [b"dense"])
    group.create_dataset("shape", data=np.array([synapse.out_features]))
    group.create_dataset("inFeatures", data=synapse.in_features)
    group.create_dataset("outFeatures", data=synapse.out_features)
    group.create_dataset("weight", data=_weight(synapse))
    for key, value in neuron.items():
        group.create_dataset(f"neuron/{key}", data=value)


def _sd_neuron(neuron) -> dict[str, Any]:
    return {"type": "SDNN", "activation": "relu",
            "vThMant": int(round(float(neuron.threshold) * THRESHOLD_SCALE))}


def _cuba_neuron(neuron) -> dict[str, Any]:
    return {"type": "CUBA", "iDecay": int(neuron.current_decay),
            "vDecay": int(neuron.voltage_decay),
            "vThMant": int(round(neuron.threshold * THRESHOLD_SCALE)), "refDelay": 1,
            "gradedSpike": bool(neuron.graded_spike)}


def _float(t: torch.Tensor) -> np.ndarray:
    return t.detach().numpy().astype(np.float32)


def _readout(group: h5py.Group, block) -> None:
    """The readout for the host: exact float weights (and lava-dl's mantissas/exponent)."""
    with torch.no_grad():
        group.create_dataset("weight", data=_float(block.synapse.quantized_weight()))
    group.create_dataset("weight_mant", data=_weight(block.synapse))
    group.create_dataset("weight_exp", data=block.synapse.weight_exponent)
    if block.bias is not None:
        group.create_dataset("bias", data=_float(block.bias))
    if isinstance(block, SDOutput):
        group.create_dataset("kind", (1,), "S10", [b"sigma"])
    else:  # CubaReadout
        group.create_dataset("kind", (1,), "S10", [b"leaky"])
        group.create_dataset("iDecay", data=int(block.current_decay))
        group.create_dataset("vDecay", data=int(block.voltage_decay))


def _host(config) -> dict[str, Any]:
    """What the host runs and how netx must be told (``docs/deploy.md``)."""
    if config.neuron == "sd":
        return {"dense_layers": 0, "skip_layers": 1, "input_message_bits": 16,
                "input": "delta events of the 8-bit observation, in units of 1/4096"}
    return {"dense_layers": 1, "skip_layers": 2, "input_message_bits": 0,
            "input": "binary spikes of the first CUBA layer"}


def export_netx(policy, path: str | Path, force: bool = False) -> Path:
    """Write ``policy``'s spiking path to ``path`` (an existing file needs ``force``)."""
    path = Path(path)
    if path.exists() and not force:
        raise ValueError(f"{path} exists; pass --force to overwrite it")
    sfe, san = _blocks(policy)
    obs = policy.features_extractor.obs_config
    config = policy.features_extractor.snn_config
    *hidden_san, out = san
    with replacing(path) as tmp, h5py.File(tmp, "w") as f:
        layers = f.create_group("layer")
        g = layers.create_group("0")
        g.create_dataset("type", (1,), "S10", [b"input"])
        g.create_dataset("shape", data=np.array([input_width(obs)]))
        if config.neuron == "sd":  # the delta encoder of the 8-bit observation
            first, *sfe = sfe
            for key, value in {"type": "SDNN", "activation": "identity",
                               "vThMant": _sd_neuron(first.neuron)["vThMant"]}.items():
                g.create_dataset(f"neuron/{key}", data=value)
        for i, block in enumerate((*sfe, *hidden_san), start=1):
            g = layers.create_group(str(i))
            if isinstance(block, SDDense):
                _dense(g, block.synapse, _sd_neuron(block.neuron))
                g.create_dataset("sigma_bias", data=_float(block.effective_bias()))
            else:  # CubaDense
                _dense(g, block.synapse, _cuba_neuron(block.neuron))
        _readout(f.create_group("readout"), out)
        meta = {"format": FORMAT, "algo": policy.spec["algo"], "neuron": config.neuron,
                "policy_sha256": policy.spec.get("sha256"), "obs_config": vars(obs),
                "delay": config.delay, "quantized": config.quantized,
                "fixed_point": config.fixed_point, "host": _host(config),
                "latency": "one time step per dense layer the chip runs",
                "decoding": "mean of the readout over bins [delay, delay + valid humans)"}
        f.create_dataset("sinrl", data=json.dumps(meta))
    return path


def input_width(obs: ObservationConfig) -> int:
    """The input width: the robot's features stacked on one human's."""
    return obs.robot_features + obs.human_features


def _text(value) -> str:
    value = value[()] if isinstance(value, h5py.Dataset) else value
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0]
    return value.decode("ascii") if isinstance(value, bytes) else str(value)


def _read_layer(g: h5py.Group) -> Layer:
    n = g["neuron"] if "neuron" in g else {}

    def value(key: str, default: int = 0) -> int:
        return int(n[key][()]) if key in n else default

    weight = np.asarray(g["weight"], np.float32) / np.float32(WEIGHT_SCALE)
    bias = np.asarray(g["sigma_bias"], np.float32) if "sigma_bias" in g else None
    return Layer(weight, bias, value("vThMant"), value("iDecay"), value("vDecay"),
                 bool(value("gradedSpike")))


def _read_readout(g: h5py.Group) -> Layer:
    leaky = _text(g["kind"]) == "leaky"
    return Layer(np.asarray(g["weight"], np.float32),
                 np.asarray(g["bias"], np.float32) if "bias" in g else None,
                 (1 << 18) - 1 if leaky else 0,
                 int(g["iDecay"][()]) if leaky else 0, int(g["vDecay"][()]) if leaky else 0,
                 readout=leaky)


def load_netx(path: str | Path) -> NetxNetwork:
    """Read a netx file written by :func:`export_netx`; a file that is not one (or an older
    format) is a ``ValueError`` naming it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"netx file {path} does not exist")
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise ValueError(f"{path} is not an HDF5 file: {err}") from err
    with f:
        if "layer" not in f or "sinrl" not in f:
            raise ValueError(f"{path} is not a netx file written by sinrl export (no /layer "
                             "or /sinrl)")
        meta = json.loads(_text(f["sinrl"]))
        if meta.get("format") != FORMAT:
            raise ValueError(f"{path} is a {meta.get('format')!r} file; this sinrl reads "
                             f"{FORMAT!r}: export the model again")
        first = f["layer"]["0"]
        theta = int(first["neuron"]["vThMant"][()]) if "neuron" in first else 0
        layers = [_read_layer(f["layer"][str(i)]) for i in range(1, len(f["layer"]))]
        return NetxNetwork(np.float32(theta / THRESHOLD_SCALE), layers,
                           _read_readout(f["readout"]), meta)


# --- the reference simulator -------------------------------------------------------------

_F32 = np.float32
_QUANT_STEPS = _F32(WEIGHT_SCALE / 2)  # the input's 8-bit quantization: steps of 1/32


def _sd_neuron_run(z: np.ndarray, bias: np.ndarray, theta: np.float32, accumulate: bool,
                   quantized: bool) -> np.ndarray:
    """Sigma-delta events of ``z`` ``(T, B, F)``: ``a = relu(sigma(z) + bias)`` (or ``z``),
    ``d = a - sent``, an event ``d`` where ``|d| >= theta``, floored to 1/4096."""
    events = np.zeros_like(z)
    total = np.zeros(z.shape[1:], _F32)
    recon = np.zeros(z.shape[1:], _F32)
    for t in range(z.shape[0]):
        if accumulate:
            total = total + z[t]
            a = np.maximum(total + bias, _F32(0.0))
        else:
            a = z[t]
        d = a - recon
        y = d * (np.abs(d) >= theta).astype(_F32)
        recon = recon + y
        events[t] = np.floor(y * _F32(STATE_SCALE)) * _F32(1.0 / STATE_SCALE) if quantized \
            else y
    return events


def _trunc_div(prod: np.ndarray) -> np.ndarray:
    """Integer division by 4096 rounding toward zero (Loihi's decay arithmetic)."""
    return (prod + ((prod >> 63) & (STATE_SCALE - 1))) >> 12


def _cuba_run(z: np.ndarray, layer: Layer) -> np.ndarray:
    """A CUBA layer on synaptic input ``z`` ``(T, B, F)``: integer current and voltage in
    1/4096 with Loihi's truncating decay. A spiking layer resets at the threshold and sends
    its spikes one bin later (lava-dl's delay); the readout returns its voltage + bias."""
    keep_i, keep_v = STATE_SCALE - layer.i_decay, STATE_SCALE - layer.v_decay
    limit = layer.v_th_mant / THRESHOLD_SCALE + 0.01 / STATE_SCALE
    u = np.zeros(z.shape[1:], np.int64)
    v = np.zeros(z.shape[1:], np.int64)
    out = np.zeros_like(z)
    scale = _F32(STATE_SCALE)
    for t in range(z.shape[0]):
        u = _trunc_div(u * keep_i) + (z[t] * scale).astype(np.int64)
        current = u.astype(_F32) / scale
        new = _trunc_div(v * keep_v) + (current * scale).astype(np.int64)
        volt = new.astype(_F32) / scale
        if layer.readout:
            v, out[t] = new, volt
            continue
        v = new * (new < limit * STATE_SCALE)
        fired = (volt >= _F32(limit)).astype(_F32)
        if t + 1 < z.shape[0]:
            out[t + 1] = volt * fired if layer.graded else fired
    return out + layer.bias if layer.readout and layer.bias is not None else out


def _synapse(x: np.ndarray, layer: Layer) -> np.ndarray:
    """``(T, B, in)`` events through the layer's weights, ``(T, B, out)``."""
    t, b, _ = x.shape
    return (x.reshape(t * b, -1) @ layer.weight.T).reshape(t, b, -1).astype(_F32)


def input_bins(meta: dict[str, Any], obs: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The network's input ``(T, B, 6 + F)`` for observations ``(B, D)``, laid out as the
    policy lays it out (bin ``t`` = the robot on the ``t``-th closest human, padding trimmed,
    ``delay`` empty bins after), the valid humans ``(B,)`` and the bins processed ``(B,)``."""
    config = ObservationConfig.from_dict(meta["obs_config"])
    robot, humans, mask = split_observation(torch.as_tensor(obs, dtype=torch.float32), config)
    humans, mask = trim_padding(humans, mask)
    delay = int(meta["delay"])
    x = time_first(stack_agents(robot, humans, mask, delay)).numpy()
    n_valid = mask.sum(1).numpy().astype(np.int64)
    return x, n_valid, np.maximum(n_valid, 1) + delay


def _layer_run(net: NetxNetwork, layer: Layer, h: np.ndarray) -> np.ndarray:
    if net.neuron == "sd":
        return _sd_neuron_run(_synapse(h, layer), layer.bias, _threshold(layer), True,
                              bool(net.meta["quantized"]))
    return _cuba_run(_synapse(h, layer), layer)


def host_input(net: NetxNetwork, obs: np.ndarray
               ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """What the host computes before the chip, for observations ``(B, D)``: the outputs
    ``(T, B, F)`` of the input bins and of each layer the host runs (the last is what it
    streams to the chip: SD's delta events of the 8-bit input, CUBA's first-layer spikes),
    the valid humans ``(B,)`` and the bins processed ``(B,)``."""
    x, n_valid, processed = input_bins(net.meta, obs)
    if net.neuron == "sd":
        x = np.clip(np.rint(x * _QUANT_STEPS), -128, 127).astype(_F32) / _QUANT_STEPS
        return [_sd_neuron_run(x, np.zeros(x.shape[2], _F32), net.input_threshold, False,
                               bool(net.meta["quantized"]))], n_valid, processed
    outputs = [h := x]
    for layer in net.layers[:net.host_layers]:
        outputs.append(h := _layer_run(net, layer, h))
    return outputs, n_valid, processed


def to_chip(net: NetxNetwork, streamed: np.ndarray) -> np.ndarray:
    """The host's stream ``(T, B, F)`` (the last of :func:`host_input`) as the chip's input
    messages ``(B, T, F)`` int64: graded events in units of 1/4096, binary spikes as 0/1."""
    graded = net.neuron == "sd" or net.layers[net.host_layers - 1].graded  # what it sends
    stream = streamed * STATE_SCALE if graded else streamed
    return np.rint(stream).astype(np.int64).transpose(1, 0, 2)


def from_chip(net: NetxNetwork, recorded: list[np.ndarray], bins: int) -> list[np.ndarray]:
    """The chip layers' recorded output messages (one ``(B, S, F)`` per layer the chip runs,
    as a Lava sink records them) as the host's events ``(T, B, F)`` over ``bins`` bins: SD's
    layers lag one step each behind their input (CUBA's one-bin delay is the chip's own), and
    graded messages come in units of 1/4096."""
    outputs = []
    for k, (layer, out) in enumerate(zip(net.layers[net.host_layers:], recorded, strict=True)):
        offset = k + 1 if net.neuron == "sd" else 0
        seg = out[:, offset: offset + bins].astype(_F32)
        graded = net.neuron == "sd" or layer.graded
        outputs.append((seg / STATE_SCALE if graded else seg).transpose(1, 0, 2))
    return outputs


def chip_layers(net: NetxNetwork, streamed: np.ndarray) -> list[np.ndarray]:
    """The outputs ``(T, B, F)`` of the layers the chip runs, on the host's stream (without
    the chip's latency of one step per layer)."""
    outputs = [h := streamed]
    for layer in net.layers[net.host_layers:]:
        outputs.append(h := _layer_run(net, layer, h))
    return outputs[1:]


def decode(net: NetxNetwork, last: np.ndarray, n_valid: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """The host's readout of the last layer's events ``(T, B, F)``: the action means
    ``(B, 2)`` and the readout's values ``(T, B, 2)`` (for the event counts)."""
    if net.neuron == "sd":
        values = np.cumsum(_synapse(last, net.readout), axis=0, dtype=_F32) + net.readout.bias
        return _sd_readout(last, n_valid, net.readout), values
    return leaky_readout(net.readout, last, n_valid, int(net.meta["delay"]))


def leaky_readout(layer: Layer, last: np.ndarray, n_valid: np.ndarray, delay: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """CUBA's readout (a non-spiking neuron in lava-dl's fixed point) of the last layer's
    spikes ``(T, B, F)``, averaged over bins ``[delay, delay + n_valid)``: the means
    ``(B, 2)`` and the values ``(T, B, 2)``."""
    values = _cuba_run(_synapse(last.astype(_F32), layer), layer)
    t = np.arange(last.shape[0])[:, None]
    window = ((t >= delay) & (t < delay + np.maximum(n_valid, 1))).astype(_F32)  # (T, B)
    total = values[0] * window[0][:, None]
    for step in range(1, last.shape[0]):  # in time order, as the policy sums
        total = total + values[step] * window[step][:, None]
    return total / window.sum(0)[:, None], values


def run_netx(net: NetxNetwork, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Run the file's network on observations ``(B, D)``: the action means ``(B, 2)`` and the
    events (nonzero outputs) of every layer in each sample's processed bins ``(B, L)``
    (input, every dense layer, readout: the policy's event counts)."""
    host, n_valid, processed = host_input(net, obs)
    chip = chip_layers(net, host[-1])
    mean, values = decode(net, chip[-1], n_valid)
    return mean, event_counts([*host, *chip, values], processed)


def _threshold(layer: Layer) -> np.float32:
    return _F32(layer.v_th_mant / THRESHOLD_SCALE)


def _sd_readout(h: np.ndarray, n_valid: np.ndarray, out: Layer) -> np.ndarray:
    """The sigma readout's window mean as the policy computes it: the accumulated mean of
    the last events, then the weights (summed in input order), then the bias."""
    steps, b, width = h.shape
    n = np.maximum(n_valid, 1)
    hidden = np.zeros((b, width), _F32)
    for t in range(steps):
        w = (n - t).astype(_F32) / n.astype(_F32)
        hidden += np.where((t < n)[:, None], w[:, None] * h[t], _F32(0.0))
    weight = out.weight.T  # (in, out)
    acc = np.zeros((b, weight.shape[1]), _F32)
    for k in range(width):
        acc = acc + hidden[:, k, None] * weight[k][None, :]
    return acc + out.bias


def event_counts(outputs: list[np.ndarray], processed: np.ndarray) -> np.ndarray:
    """``(B, L)`` nonzero values of each layer's output in each sample's processed bins."""
    t = np.arange(outputs[0].shape[0])[:, None]
    valid = t < processed[None, :]  # (T, B)
    return np.stack([((o != 0) & valid[:, :, None]).sum((0, 2)) for o in outputs], 1)
