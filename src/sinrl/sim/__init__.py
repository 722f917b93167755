"""Batched 2-D crowd simulation (numpy and numba only; no torch, no gymnasium).

Arrays are ``(E, N, ...)``: ``E`` environments, ``N`` agents, the robot at index 0.
"""

from sinrl.sim.awareness import AWARENESS_PRESETS, AwarenessMix
from sinrl.sim.config import (
    DEFAULT_AGENTS,
    HUMAN_MODELS,
    SCENARIOS,
    OrcaConfig,
    SfmConfig,
    SimConfig,
)
from sinrl.sim.dynamics import COLLISION, EVENT_NAMES, GOAL, RUNNING, TIMEOUT, step
from sinrl.sim.scenarios import Layout, sample_layout
from sinrl.sim.simulator import CrowdSim
from sinrl.sim.state import CrowdState

__all__ = [
    "AWARENESS_PRESETS", "COLLISION", "DEFAULT_AGENTS", "EVENT_NAMES", "GOAL", "HUMAN_MODELS",
    "RUNNING", "SCENARIOS", "TIMEOUT", "AwarenessMix", "CrowdSim", "CrowdState", "Layout",
    "OrcaConfig", "SfmConfig", "SimConfig", "sample_layout", "step",
]
