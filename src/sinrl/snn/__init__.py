"""Spiking neurons with lava-dl semantics, blocks, networks and event counters (torch only;
knows nothing of environments or RL)."""

from sinrl.snn.neurons import CubaNeuron, SigmaDeltaNeuron, delta_encode
from sinrl.snn.quantize import quantize_8bit

__all__ = ["CubaNeuron", "SigmaDeltaNeuron", "delta_encode", "quantize_8bit"]
