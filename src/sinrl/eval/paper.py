"""The paper's experiment: the lists its grid, claims and report are made of.

The registries (:data:`sinrl.sim.SCENARIOS`, the approaches) are the universe a user chooses
from; an experiment names its own members, so a scenario added by the project (the walled
scenes) or by a plug-in never changes the paper's grid, its claims or its column order.
"""

from __future__ import annotations

#: the paper's three scenarios, in its column order
PAPER_SCENARIOS: tuple[str, ...] = ("circle_interaction", "circle_crossing", "random")
#: the approaches of the paper's grid (``sinrl reproduce``), in its table's order
PAPER_APPROACHES: tuple[str, ...] = ("spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo", "sarl")
#: the training scenario of the paper's main group (its claims, the density sweep, the
#: behaviour figure); its runs are named by their approach alone
MAIN_SCENARIO = "circle_crossing"


def run_label(algo: str, train_scenario: str) -> str:
    """A run's name in every table and figure: its approach, and its training scenario
    unless that is :data:`MAIN_SCENARIO` or none (a model-based robot, ``""`` or a name
    starting with ``none``)."""
    if not train_scenario or train_scenario == MAIN_SCENARIO or \
            train_scenario.startswith("none"):
        return algo
    return f"{algo} ({train_scenario.replace('_', ' ')})"
