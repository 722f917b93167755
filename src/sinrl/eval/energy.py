"""Energy per inference on the devices of ``devices.json`` (the paper's six and any added
there; paper §"Energy Calculation", docs/decisions.md, Energy).

``E = N_synops E_synop + N_neuron_updates E_neuron``, with neuromorphic synaptic operations
(events × fan-out) on event-driven devices and conventional ones (every connection, every
bin) elsewhere. The per-operation energies and their sources are in ``devices.json``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np

from sinrl.configs import check_choice, check_mapping, check_range, check_types, from_mapping
from sinrl.snn.counting import EventCounts, OpCounts

DEVICE_KINDS = ("conventional", "neuromorphic")


@dataclass(frozen=True)
class Device:
    """One device of the energy estimate: energy per synaptic operation and per neuron
    update (J), and whether it is event-driven (``neuromorphic``) or computes every
    connection in every bin (``conventional``)."""

    name: str
    synop: float
    neuron: float
    kind: str
    label: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        check_types(self, f"devices.{self.name}")
        check_range(f"devices.{self.name}.synop", self.synop, 0.0, 1.0)
        check_range(f"devices.{self.name}.neuron", self.neuron, 0.0, 1.0)
        check_choice(f"devices.{self.name}.kind", self.kind, DEVICE_KINDS)
        if not self.label:
            object.__setattr__(self, "label", self.name)


def read_devices(data: dict) -> dict[str, Device]:
    """Devices from a ``devices.json`` mapping ``{"devices": {name: fields}}``; unknown or
    missing fields and bad values are a ``ValueError`` naming the device and the fields."""
    entries = check_mapping(data, "devices.json").get("devices")
    out = {}
    for name, fields in check_mapping(entries, "devices.json devices").items():
        out[name] = from_mapping(Device, {"name": name, **check_mapping(
            fields, f"devices.{name}")}, f"devices.{name}")
    return out


@cache
def devices() -> dict[str, Device]:
    """The devices of ``devices.json`` in order: the paper's six (``cpu_x86 ... loihi``) first."""
    data = json.loads(resources.files("sinrl.eval").joinpath("devices.json").read_text())
    return read_devices(data)


def energy_joules(synops_neuromorphic: np.ndarray, synops_conventional: np.ndarray,
                  neuron_updates: np.ndarray, device: Device) -> np.ndarray:
    """Energy (J) per inference for one device; arrays are per inference."""
    synops = synops_neuromorphic if device.kind == "neuromorphic" else synops_conventional
    return np.asarray(synops) * device.synop + np.asarray(neuron_updates) * device.neuron


def energy_report(counts: OpCounts | EventCounts,
                  chosen: dict[str, Device] | None = None) -> dict[str, dict[str, float]]:
    """Mean and std of the energy (µJ) and synaptic operations per device over the batch
    (every device of :func:`devices`, or those ``chosen``)."""
    if isinstance(counts, EventCounts):
        counts = counts.op_counts()
    conv, upd = np.asarray(counts.synops_conventional), np.asarray(counts.neuron_updates)
    nm = conv if counts.synops_neuromorphic is None else np.asarray(counts.synops_neuromorphic)
    out = {}
    for name, dev in (devices() if chosen is None else chosen).items():
        e = energy_joules(nm, conv, upd, dev) * 1e6
        syn = nm if dev.kind == "neuromorphic" else conv
        out[name] = {"energy_uj_mean": float(e.mean()), "energy_uj_std": float(e.std()),
                     "synops_mean": float(syn.mean()), "neuron_updates": float(upd.mean())}
    return out


class ObservationRecorder:
    """Wraps a policy and keeps every observation batch it is asked to act on."""

    def __init__(self, policy) -> None:
        self.policy = policy
        self.batches: list[np.ndarray] = []

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        self.batches.append(np.array(obs, copy=True))
        return self.policy.predict(obs, state, episode_start, deterministic)

    def observations(self) -> np.ndarray:
        return np.concatenate(self.batches)


def energy_of_counts(counts: OpCounts, inferences: int) -> dict:
    """``energy.json`` content of ``inferences`` inferences counted as ``counts`` (an
    approach's ``count_ops``): every device for a spiking path, the conventional ones for a
    dense network (it has no events for an event-driven device to skip)."""
    chosen = {name: dev for name, dev in devices().items()
              if counts.synops_neuromorphic is not None or dev.kind == "conventional"}
    return {"devices": energy_report(counts, chosen), "layers": counts.layers,
            "inferences": int(inferences), "kind": counts.kind}
