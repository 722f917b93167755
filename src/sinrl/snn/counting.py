"""Event counting on the deployed spiking path, for the energy estimate (docs/decisions.md, Energy).

Forward hooks record every block's output during one batched inference. Layer ``l`` is the
output of block ``l`` (for CUBA, whose input is injected as current, layer 0 is the input
itself); its fan-out ``c_{l,n}`` is the number of nonzero quantized weights leaving neuron
``n`` into the next block (0 for the last block). With ``T_b`` the time bins processed for
sample ``b``:

* neuromorphic synaptic operations: ``sum_{t,l,n} [s_{t,l,n} != 0] c_{l,n}`` (a nonzero
  graded event counts as one event);
* conventional synaptic operations: ``T_b sum_{l,n} c_{l,n}``;
* neuron updates: ``T_b N_neurons`` (every neuron of every spiking block, every bin).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import torch
from torch import nn

from sinrl.snn.blocks import SDInput


@dataclass(frozen=True)
class OpCounts:
    """What the energy estimate needs of ``B`` inferences, whatever the network: an
    approach's ``count_ops(policy, obs)`` returns it (its registry entry).

    Attributes:
        kind: ``"spiking"`` (events of a spiking path) or ``"dense"`` (an ANN's MACs).
        synops_conventional: ``(B,)`` synaptic operations of a device that computes every
            connection in every time step.
        neuron_updates: ``(B,)`` neuron (unit) updates.
        synops_neuromorphic: ``(B,)`` synaptic operations of an event-driven device (events
            × fan-out); ``None``: the network does not run on one (a dense ANN).
        layers: per layer, what a report shows of it (``event_rates`` of a spiking path).
    """

    kind: Literal["spiking", "dense"]
    synops_conventional: np.ndarray
    neuron_updates: np.ndarray
    synops_neuromorphic: np.ndarray | None = None
    layers: list[dict[str, float]] = field(default_factory=list)


@dataclass
class EventCounts:
    """Counts of one batched inference (``B`` samples, ``L`` layers, ``T`` bins).

    Attributes:
        names: the ``L`` layer names.
        events: ``(B, L, T)`` events per layer and time bin (valid bins only, else 0).
        fan_out: per layer, ``(F_l,)`` fan-out of each neuron.
        neurons: ``(L,)`` neurons per layer (0 for an injected input).
        bins: ``(B,)`` time bins processed per sample.
        synops_neuromorphic, synops_conventional, neuron_updates: ``(B,)``.
    """

    names: list[str]
    events: torch.Tensor
    fan_out: list[torch.Tensor]
    neurons: torch.Tensor
    bins: torch.Tensor
    synops_neuromorphic: torch.Tensor
    synops_conventional: torch.Tensor
    neuron_updates: torch.Tensor

    def op_counts(self) -> OpCounts:
        """These counts as the energy estimate takes them."""
        return OpCounts("spiking", self.synops_conventional.double().numpy(),
                        self.neuron_updates.double().numpy(),
                        self.synops_neuromorphic.double().numpy(), self.event_rates())

    def event_rates(self) -> list[dict[str, float]]:
        """Per layer: mean events per bin and the fraction of neurons active per bin."""
        out = []
        bins = self.bins.sum().clamp(min=1)
        for k, name in enumerate(self.names):
            width = max(int(self.fan_out[k].numel()), 1)
            per_bin = float(self.events[:, k].sum() / bins)
            out.append({"layer": name, "events_per_bin": per_bin, "activity": per_bin / width,
                        "neurons": int(self.neurons[k])})
        return out


def _synapse_weight(block: nn.Module) -> torch.Tensor | None:
    synapse = getattr(block, "synapse", None)
    return None if synapse is None else synapse.quantized_weight().detach()


def count_events(path: Sequence[tuple[str, nn.Module]], run: Callable[[], object],
                 bins: torch.Tensor) -> EventCounts:
    """Run ``run()`` (one inference through ``path``) while recording every block's output.

    Args:
        path: ``(name, block)`` in the order events flow; block ``l``'s output feeds
            block ``l + 1``'s synapse.
        run: a callable doing the forward pass.
        bins: ``(B,)`` number of time bins processed per sample (bins ``0..bins-1``).
    """
    records: dict[str, torch.Tensor] = {}
    hooks = []
    first = path[0][1]
    injected = not isinstance(first, SDInput)
    if injected:
        hooks.append(first.register_forward_pre_hook(
            lambda _m, args: records.__setitem__("input", args[0].detach())))
    for name, block in path:
        hooks.append(block.register_forward_hook(
            lambda _m, _a, out, name=name: records.__setitem__(name, out.detach())))
    try:
        with torch.no_grad():
            run()
    finally:
        for h in hooks:
            h.remove()
    names = (["input"] if injected else []) + [name for name, _ in path]
    blocks = ([None] if injected else []) + [block for _, block in path]
    outputs = [records[n] for n in names]
    steps = outputs[0].shape[-1]
    valid = (torch.arange(steps)[None] < bins[:, None]).to(outputs[0].dtype)  # (B, T)
    fan_out, neurons, events = [], [], []
    for k, out in enumerate(outputs):
        nxt = blocks[k + 1] if k + 1 < len(blocks) else None
        w = None if nxt is None else _synapse_weight(nxt)
        fan_out.append(torch.zeros(out.shape[1]) if w is None else (w != 0).sum(0).float())
        neurons.append(0 if blocks[k] is None else out.shape[1])
        events.append((out != 0).to(valid.dtype) * valid[:, None])
    fan = [f.to(valid.dtype) for f in fan_out]
    syn_nm = sum(torch.einsum("bft,f->b", e, f) for e, f in zip(events, fan, strict=True))
    total_c = sum(float(f.sum()) for f in fan)
    n_neurons = float(sum(neurons))
    b = bins.to(valid.dtype)
    return EventCounts(names, torch.stack([e.sum(1) for e in events], 1), fan_out,
                       torch.tensor(neurons), bins, syn_nm, b * total_c, b * n_neurons)
