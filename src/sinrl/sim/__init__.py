"""Batched 2-D crowd simulation (numpy and numba only; no torch, no gymnasium).

Arrays are ``(E, N, ...)``: ``E`` environments, ``N`` agents, the robot at index 0.
"""

from sinrl.sim.awareness import AWARENESS_PRESETS, AwarenessMix
from sinrl.sim.config import OrcaConfig, SfmConfig, SimConfig
from sinrl.sim.dynamics import (
    COLLISION,
    EVENT_NAMES,
    GOAL,
    OBSTACLE,
    RUNNING,
    TIMEOUT,
    outcome_class,
    step,
)
from sinrl.sim.scenarios import SCENARIOS, Layout, Scenario, get_scenario, sample_layout
from sinrl.sim.scenarios import register as register_scenario
from sinrl.sim.simulator import CrowdSim
from sinrl.sim.state import CrowdState

__all__ = [
    "AWARENESS_PRESETS", "COLLISION", "EVENT_NAMES", "GOAL", "OBSTACLE", "RUNNING",
    "SCENARIOS", "TIMEOUT", "AwarenessMix", "CrowdSim", "CrowdState", "Layout", "OrcaConfig",
    "Scenario", "SfmConfig", "SimConfig", "get_scenario", "register_scenario", "sample_layout",
    "outcome_class", "step",
]
