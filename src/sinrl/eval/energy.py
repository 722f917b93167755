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
import torch
import torch.nn.functional as F

from sinrl.configs import check_choice, check_mapping, check_range, check_types, from_mapping
from sinrl.envs.observation import ObservationConfig, split_observation
from sinrl.policies.spiking import SpikingActorCriticPolicy
from sinrl.snn.counting import EventCounts, count_events
from sinrl.snn.networks import spiking_path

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


def spiking_counts(policy, obs: np.ndarray, batch: int = 1024) -> EventCounts:
    """Event counts of the deployed spiking path SFE -> SAN on every row of ``obs``."""
    extractor, heads = policy.features_extractor, policy.mlp_extractor
    path = spiking_path(extractor.sfe, heads.san)
    parts = []
    for lo in range(0, len(obs), batch):
        x = torch.as_tensor(obs[lo:lo + batch])
        _, mask = extractor(x)
        bins = mask.sum(1).clamp(min=1).long() + heads.config.delay
        parts.append(count_events(path, lambda x=x: heads.san(extractor(x)[0]), bins))
    return _concat(parts)


def _concat(parts: list[EventCounts]) -> EventCounts:
    steps = max(p.events.shape[-1] for p in parts)
    events = torch.cat([F.pad(p.events, (0, steps - p.events.shape[-1])) for p in parts])
    first = parts[0]
    return EventCounts(first.names, events, first.fan_out, first.neurons,
                       torch.cat([p.bins for p in parts]),
                       torch.cat([p.synops_neuromorphic for p in parts]),
                       torch.cat([p.synops_conventional for p in parts]),
                       torch.cat([p.neuron_updates for p in parts]))


def dense_counts(policy, obs: np.ndarray) -> dict[str, np.ndarray]:
    """Conventional cost of a non-spiking policy (SI-PPO): MACs of its LSTM and MLPs as
    synaptic operations, hidden units × steps as neuron updates, per inference."""
    ext = policy.features_extractor
    cfg: ObservationConfig = ext.obs_config
    _, _, mask = split_observation(obs, cfg)
    steps = np.maximum(mask.sum(1), 1)
    lstm = ext.lstm
    h, inp = lstm.hidden_size, lstm.input_size
    lstm_macs = 4 * h * (inp + h)
    linears = [m for m in policy.mlp_extractor.policy_net if hasattr(m, "weight")]
    mlp_macs = sum(m.weight.numel() for m in linears) + policy.action_net.weight.numel()
    mlp_units = sum(m.weight.shape[0] for m in linears) + policy.action_net.weight.shape[0]
    synops = steps * lstm_macs + mlp_macs
    updates = steps * 4 * h + mlp_units
    return {"synops_conventional": synops.astype(float), "neuron_updates": updates.astype(float)}


def energy_of_policy(policy, obs: np.ndarray) -> dict:
    """``energy.json`` content for ``policy`` acting on every row of ``obs``."""
    if isinstance(policy, SpikingActorCriticPolicy):
        counts = spiking_counts(policy, obs)
        return {"devices": energy_report(counts), "layers": counts.event_rates(),
                "inferences": int(len(obs)), "kind": "spiking"}
    dense = dense_counts(policy, obs)
    out = {}
    for name, dev in devices().items():
        if dev.kind != "conventional":
            continue
        e = energy_joules(0, dense["synops_conventional"], dense["neuron_updates"], dev) * 1e6
        out[name] = {"energy_uj_mean": float(e.mean()), "energy_uj_std": float(e.std()),
                     "synops_mean": float(dense["synops_conventional"].mean()),
                     "neuron_updates": float(dense["neuron_updates"].mean())}
    return {"devices": out, "layers": [], "inferences": int(len(obs)), "kind": "dense"}
