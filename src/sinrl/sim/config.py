"""Configuration of the crowd simulator (docs/decisions.md, Simulation and Scenarios).

Every project decision (PD) of the specification is a field here with its default, so a run's
saved config records it. Configs are validated when built: a bad value raises ``ValueError``
naming the field, the value and the valid range or choices.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from sinrl.configs import (
    check_choice,
    check_interval,
    check_range,
    check_types,
    from_mapping,
)
from sinrl.sim.awareness import AwarenessMix, resolve_awareness
from sinrl.sim.motion import MOTION_MODELS
from sinrl.sim.scenarios import SCENARIOS

#: the most agents one environment may hold, and the fastest preferred speed (m/s)
MAX_AGENTS = 1000
MAX_SPEED = 10.0
#: the longest episode (steps) and the largest arena (metres) a config may ask for: the
#: episode arrays of an evaluation grow with the time limit, and the parking place of absent
#: humans (10 km) must stay out of reach
MAX_TIME_LIMIT = 100_000
MAX_ARENA = 1000.0


@dataclass(frozen=True)
class OrcaConfig:
    """ORCA parameters (CrowdNav's values; ``time_horizon_obst``: how far ahead walls are
    avoided, CrowdNav's 5 s)."""

    neighbor_dist: float = 10.0
    max_neighbors: int = 10
    time_horizon: float = 5.0
    time_horizon_obst: float = 5.0

    def __post_init__(self) -> None:
        check_types(self, "sim.orca")
        check_range("orca.neighbor_dist", self.neighbor_dist, 0.0, low_open=True)
        check_range("orca.max_neighbors", self.max_neighbors, 1)
        check_range("orca.time_horizon", self.time_horizon, 0.0, low_open=True)
        check_range("orca.time_horizon_obst", self.time_horizon_obst, 0.0, low_open=True)


@dataclass(frozen=True)
class SfmConfig:
    """Social force model parameters (Helbing & Molnár; circular form, PD).

    ``F_i = (v_pref_i e_i - v_i) / tau + sum_j A exp((r_ij - d_ij) / B) w_ij n_ij`` with
    ``r_ij = r_i + r_prox_i + r_j`` and anisotropy ``w_ij = lam + (1 - lam)(1 + cos phi_ij) / 2``;
    each obstacle adds ``A_w exp((r_i - d_iw) / B_w)`` from its nearest point
    (``wall_strength``, ``wall_range``: docs/decisions.md, Obstacles).
    """

    tau: float = 0.5
    strength: float = 4.0
    range: float = 0.3
    anisotropy: float = 0.35
    neighbor_dist: float = 10.0
    wall_strength: float = 10.0
    wall_range: float = 0.2

    def __post_init__(self) -> None:
        check_types(self, "sim.sfm")
        check_range("sfm.tau", self.tau, 0.0, low_open=True)
        check_range("sfm.strength", self.strength, 0.0)
        check_range("sfm.range", self.range, 0.0, low_open=True)
        check_range("sfm.anisotropy", self.anisotropy, 0.0, 1.0)
        check_range("sfm.neighbor_dist", self.neighbor_dist, 0.0, low_open=True)
        check_range("sfm.wall_strength", self.wall_strength, 0.0)
        check_range("sfm.wall_range", self.wall_range, 0.0, low_open=True)


#: where a standing human of a varied episode stands (:class:`VariationConfig`)
STANDING_AT = ("start", "path")


@dataclass(frozen=True)
class VariationConfig:
    """Per-episode changes to a scenario's layout (``docs/generalization.md``).

    With probability ``share`` an episode is *varied*; the others are the plain scenario (and
    draw no extra random numbers, so ``share = 0`` replays the plain scenario's episodes):

    * ``crowd``: ``(lo, hi)`` shares of the scenario's ``N - 1`` humans; the number present
      is drawn uniformly from the integers in ``[lo (N - 1), hi (N - 1)]`` (rounded inward)
      and the absent ones are parked out of everyone's reach (``sinrl.sim.scenarios.PARK``)
      and masked out of the observation;
    * ``heading``: ``(lo, hi)`` radians, the robot's initial heading is turned from its goal
      by an angle of magnitude uniform in ``[lo, hi]`` and random sign;
    * ``human_speed``: ``(lo, hi)`` m/s, the humans' preferred speeds (``None``: the
      scenario's ``v_pref_range``);
    * ``standing``: each present human stands still with this probability, where
      ``standing_at`` puts it: ``"start"`` (where the scenario starts it) or ``"path"`` (a
      uniform point of its own start-goal path, ``min_spacing`` from the robot's start and
      goal and from every other human: in the robot's way, never on its goal);
    * ``alone``: with this probability a varied episode has no human at all (the robot alone;
      otherwise ``crowd`` draws the count). 0 draws no extra random number.
    """

    share: float = 0.0
    crowd: tuple[float, float] = (1.0, 1.0)
    heading: tuple[float, float] = (0.0, 0.0)
    human_speed: tuple[float, float] | None = None
    standing: float = 0.0
    alone: float = 0.0
    standing_at: str = "start"

    def __post_init__(self) -> None:
        check_types(self, "sim.variation")
        check_range("variation.share", self.share, 0.0, 1.0)
        check_interval("variation.crowd", self.crowd)
        check_range("variation.crowd[1]", self.crowd[1], 0.0, 1.0)
        check_interval("variation.heading", self.heading)
        check_range("variation.heading[1]", self.heading[1], 0.0, math.pi)
        if self.human_speed is not None:
            check_interval("variation.human_speed", self.human_speed)
            check_range("variation.human_speed[1]", self.human_speed[1], 0.0, MAX_SPEED)
            if self.human_speed[0] <= 0:
                raise ValueError("variation.human_speed must be positive speeds, got "
                                 f"{self.human_speed!r}")
        check_range("variation.standing", self.standing, 0.0, 1.0)
        check_range("variation.alone", self.alone, 0.0, 1.0)
        check_choice("variation.standing_at", self.standing_at, STANDING_AT)

    @property
    def active(self) -> bool:
        return self.share > 0.0


@dataclass(frozen=True)
class SimConfig:
    """Simulator configuration; ``n_agents`` counts the robot and the humans.

    Lengths in metres, speeds in m/s, angles in radians, ``time_limit`` in steps of ``dt``.
    ``awareness`` is how much the humans yield to the robot: a preset name of
    :data:`~sinrl.sim.awareness.AWARENESS_PRESETS` (``courteous``, ``mixed``, ``invisible``)
    or an :class:`~sinrl.sim.awareness.AwarenessMix`.
    """

    scenario: str = "circle_crossing"
    n_agents: int | None = None
    human_model: str = "orca"
    awareness: str | AwarenessMix = "mixed"
    dt: float = 0.25
    time_limit: int = 200
    radius: float = 0.3
    v_pref_range: tuple[float, float] = (0.5, 1.0)
    proxemic_range: tuple[float, float] = (0.3, 0.7)
    goal_tolerance: float = 0.3
    max_dtheta: float = math.pi / 4
    respawn: bool = False
    circle_radius: float = 4.0
    square_size: float = 10.0
    min_spacing: float = 1.0
    interaction_radius: float = 2.0
    react_distance: float = 1.5
    orca: OrcaConfig = field(default_factory=OrcaConfig)
    sfm: SfmConfig = field(default_factory=SfmConfig)
    variation: VariationConfig = field(default_factory=VariationConfig)

    def __post_init__(self) -> None:
        if isinstance(self.awareness, dict):  # a mapping becomes a mix (or an error)
            object.__setattr__(self, "awareness", resolve_awareness(self.awareness))
        check_types(self, "sim")
        check_choice("scenario", self.scenario, tuple(SCENARIOS))
        check_choice("human_model", self.human_model, tuple(MOTION_MODELS))
        resolve_awareness(self.awareness)
        if self.n_agents is not None:
            check_range("n_agents", self.n_agents, 1, MAX_AGENTS)
        check_range("dt", self.dt, 0.0, 10.0, low_open=True)
        check_range("time_limit", self.time_limit, 1, MAX_TIME_LIMIT)
        check_range("radius", self.radius, 0.0, 10.0, low_open=True)
        check_interval("v_pref_range", self.v_pref_range)
        check_range("v_pref_range[1]", self.v_pref_range[1], 0.0, MAX_SPEED)
        if self.v_pref_range[0] <= 0:
            raise ValueError(f"v_pref_range must be positive speeds, got {self.v_pref_range!r}")
        check_interval("proxemic_range", self.proxemic_range)
        check_range("proxemic_range[1]", self.proxemic_range[1], 0.0, MAX_ARENA)
        check_range("max_dtheta", self.max_dtheta, 0.0, math.pi, low_open=True)
        check_range("circle_radius", self.circle_radius, 0.0, MAX_ARENA, low_open=True)
        check_range("square_size", self.square_size, 0.0, 2 * MAX_ARENA, low_open=True)
        check_range("min_spacing", self.min_spacing, 0.0, MAX_ARENA)
        check_range("interaction_radius", self.interaction_radius, 0.0, MAX_ARENA)
        check_range("react_distance", self.react_distance, 0.0, MAX_ARENA)
        check_range("goal_tolerance", self.goal_tolerance, 0.0, MAX_ARENA, low_open=True)

    @property
    def agents(self) -> int:
        """Number of agents ``N`` (robot + humans) actually simulated."""
        return self.n_agents if self.n_agents is not None else SCENARIOS[self.scenario].agents

    @property
    def awareness_mix(self) -> AwarenessMix:
        """The distribution of the humans' awareness of the robot."""
        return resolve_awareness(self.awareness)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every field (nested configs included)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimConfig:
        """Inverse of :meth:`to_dict`; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "sim")


def with_overrides(config: SimConfig, values: Mapping[str, Any]) -> SimConfig:
    """``config`` with settings replaced, validated; ``values`` maps field names (dotted for
    the nested ones: ``orca.time_horizon``) to JSON-like values (lists become tuples).

    Raises:
        ValueError: an unknown setting (the message lists the valid ones) or a bad value.
    """
    data = config.to_dict()
    nested = {"orca": OrcaConfig, "sfm": SfmConfig, "variation": VariationConfig}
    valid = [f.name for f in fields(SimConfig) if f.name not in nested] + [
        f"{section}.{f.name}" for section, cls in nested.items() for f in fields(cls)]
    for key, value in values.items():
        if key not in valid:
            raise ValueError(f"unknown simulator setting {key!r}; valid: {', '.join(valid)}")
        section, _, name = key.rpartition(".")
        target = data[section] if section else data
        target[name] = value
    return SimConfig.from_dict(data)
