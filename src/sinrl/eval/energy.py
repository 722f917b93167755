"""Energy per inference on six devices (paper §"Energy Calculation", SPEC §8).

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

from sinrl.snn.counting import EventCounts


@dataclass(frozen=True)
class Device:
    name: str
    label: str
    synop: float
    neuron: float
    kind: str
    source: str


@cache
def devices() -> dict[str, Device]:
    """The six devices of the paper's table, keyed ``cpu_x86 ... loihi``."""
    data = json.loads(resources.files("sinrl.eval").joinpath("devices.json").read_text())
    return {k: Device(name=k, **v) for k, v in data["devices"].items()}


def energy_joules(synops_neuromorphic: np.ndarray, synops_conventional: np.ndarray,
                  neuron_updates: np.ndarray, device: Device) -> np.ndarray:
    """Energy (J) per inference for one device; arrays are per inference."""
    synops = synops_neuromorphic if device.kind == "neuromorphic" else synops_conventional
    return np.asarray(synops) * device.synop + np.asarray(neuron_updates) * device.neuron


def energy_report(counts: EventCounts) -> dict[str, dict[str, float]]:
    """Mean and std of the energy (µJ) and synaptic operations per device over the batch."""
    nm = counts.synops_neuromorphic.double().numpy()
    conv = counts.synops_conventional.double().numpy()
    upd = counts.neuron_updates.double().numpy()
    out = {}
    for name, dev in devices().items():
        e = energy_joules(nm, conv, upd, dev) * 1e6
        syn = nm if dev.kind == "neuromorphic" else conv
        out[name] = {"energy_uj_mean": float(e.mean()), "energy_uj_std": float(e.std()),
                     "synops_mean": float(syn.mean()), "neuron_updates": float(upd.mean())}
    return out
