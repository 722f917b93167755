"""Evaluation suites: named sets of conditions that no training scenario shows
(``docs/generalization.md``).

A :class:`Condition` is a scenario plus simulator settings laid over the humans of the
evaluation (the awareness preset and human model stay the caller's), so one suite can be run
under ``mixed``, ``invisible`` or SFM humans alike. ``generalization`` probes what a policy
that learned *navigation*, not three layouts, must handle:

* ``empty_0`` / ``empty_90`` / ``empty_180``: the robot alone (``n_agents = 1``), its initial
  heading turned 0 / 90 / 180 degrees from its goal (the 90 is to either side at random);
* ``heading_90`` / ``heading_180``: the same turns among the crowd of circle crossing;
* ``standing``: every human of circle crossing stands still at a random point of its
  crossing path, in the robot's way but never on its start or goal;
* ``fast_humans``: humans preferring 1.0-1.5 m/s, faster than the robot (0.5-1.0 m/s);
* ``dense``: 16 agents on circle crossing, the circle grown to fit them;
* ``circle_interaction`` / ``random``: the paper's other two scenarios.

``walls`` is the walled scenes (``corridor``, ``doorway``, ``room``; their layouts in
``sinrl.sim.scenarios``), where no detour leaves the crowd. ``real`` is the five ETH/UCY
scenes with their pedestrians replayed on their recorded paths (``replay``: they never
react, SocNavBench's protocol) and again with ``replay_reactive`` pedestrians, who switch to
ORCA when the robot comes near (``docs/recorded.md``); the suite sets the human model
itself, the awareness stays the caller's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sinrl.configs import check_choice
from sinrl.sim import SimConfig
from sinrl.sim.config import with_overrides
from sinrl.sim.scenarios import fitted_arena


@dataclass(frozen=True)
class Condition:
    """One column of a suite: ``scenario`` and the settings (``--sim`` keys) it changes."""

    name: str
    label: str
    scenario: str = "circle_crossing"
    settings: Mapping[str, Any] = field(default_factory=dict)
    fit_arena: bool = False

    def sim(self, base: SimConfig) -> SimConfig:
        """``base``'s humans (awareness, model) in this condition."""
        config = SimConfig.from_dict({**base.to_dict(), "scenario": self.scenario,
                                      "n_agents": None})
        config = with_overrides(config, dict(self.settings))
        return fitted_arena(config) if self.fit_arena else config


def _turn(degrees: float) -> dict[str, Any]:
    angle = math.radians(degrees)
    return {"variation.share": 1.0, "variation.heading": [angle, angle]}


GENERALIZATION = (
    Condition("empty_0", "alone, 0°", settings={"n_agents": 1}),
    Condition("empty_90", "alone, 90°", settings={"n_agents": 1, **_turn(90)}),
    Condition("empty_180", "alone, 180°", settings={"n_agents": 1, **_turn(180)}),
    Condition("heading_90", "crowd, 90°", settings=_turn(90)),
    Condition("heading_180", "crowd, 180°", settings=_turn(180)),
    Condition("standing", "standing humans",
              settings={"variation.share": 1.0, "variation.standing": 1.0,
                        "variation.standing_at": "path"}),
    Condition("fast_humans", "humans 1.0-1.5 m/s",
              settings={"variation.share": 1.0, "variation.human_speed": [1.0, 1.5]}),
    Condition("dense", "16 agents", settings={"n_agents": 16}, fit_arena=True),
    Condition("circle_interaction", "circle interaction", scenario="circle_interaction"),
    Condition("random", "random", scenario="random"),
)

WALLS = (
    Condition("corridor", "corridor", scenario="corridor"),
    Condition("doorway", "doorway", scenario="doorway"),
    Condition("room", "room with columns", scenario="room"),
)

REAL = tuple(
    Condition(f"{scene}{suffix}", f"{scene}{label}", scenario=scene,
              settings={"human_model": model})
    for suffix, label, model in (("", "", "replay"), ("_reactive", ", reactive",
                                                      "replay_reactive"))
    for scene in ("eth", "hotel", "univ", "zara1", "zara2"))

#: every suite by name (``sinrl eval --suite NAME``)
SUITES: dict[str, tuple[Condition, ...]] = {"generalization": GENERALIZATION, "walls": WALLS,
                                            "real": REAL}


def get_suite(name: str) -> tuple[Condition, ...]:
    """The conditions of suite ``name``; else a ``ValueError`` listing the suites."""
    check_choice("suite", name, tuple(SUITES))
    return SUITES[name]
