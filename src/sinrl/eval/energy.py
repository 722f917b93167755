"""Energy per inference on the devices of ``devices.json`` (the paper's six and any added
there; paper §"Energy Calculation", docs/decisions.md, Energy).

``E = N_synops E_synop + N_neuron_updates E_neuron``, with neuromorphic synaptic operations
(events × fan-out) on event-driven devices and conventional ones (every connection, every
bin) elsewhere. The per-operation energies and their sources are in ``devices.json``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from sinrl.configs import check_choice, check_mapping, check_range, check_types, from_mapping
from sinrl.files import read_json
from sinrl.plugins import add_entry, declare
from sinrl.plugins import load as plugin_load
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


#: the device registry: the built-in table of ``devices.json`` (the paper's six, ``cpu_x86 ...
#: loihi``, first), then the devices of plug-ins (:data:`PLUGIN_GROUP`) and of user files
#: (:func:`add_devices_file`, ``--devices``)
DEVICES: dict[str, Device] = {}
#: the entry-point group of third-party devices (a callable returning a :class:`Device`)
PLUGIN_GROUP = "sinrl.devices"
_PLUGINS_LOADED: list[bool] = []


def register_device(device: Device, replace_entry: bool = False) -> Device:
    """Add ``device`` to :data:`DEVICES` (``replace_entry`` one of the same name)."""
    return add_entry(DEVICES, device, Device, "device", replace_entry)


def devices() -> dict[str, Device]:
    """Every registered device, in order (the plug-ins' loaded on first use only: each
    load scans the installed distributions)."""
    if not _PLUGINS_LOADED:
        plugin_load(PLUGIN_GROUP)
        _PLUGINS_LOADED.append(True)
    return DEVICES


def add_devices_file(path: str | Path) -> list[str]:
    """Register the devices of a user's JSON file (``devices.json``'s format); returns their
    names. A name already registered, a missing or unknown field, a bad value or an
    unreadable file is a ``ValueError`` naming it."""
    found = read_devices(read_json(path))
    taken = [name for name in found if name in devices()]
    if taken:
        raise ValueError(f"{path}: device(s) {', '.join(taken)} are registered already; "
                         "give a device of your own another name")
    for device in found.values():
        register_device(device)
    return list(found)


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
    """Wraps a policy and keeps every observation batch it is asked to act on; it drives
    the robot as the policy does (a residual's ``action_config`` is the wrapper's too)."""

    def __init__(self, policy) -> None:
        self.policy = policy
        self.action_config = getattr(policy, "action_config", None)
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


for _device in read_devices(json.loads(
        resources.files("sinrl.eval").joinpath("devices.json").read_text())).values():
    register_device(_device)
declare(PLUGIN_GROUP, Device, register_device)
