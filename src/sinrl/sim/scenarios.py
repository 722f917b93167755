"""The scenarios: one registry entry each, with its layout sampler, default crowd, arena rule
and respawn rule (``docs/decisions.md``, Scenarios; ``docs/extending.md``).

Every layout is drawn from a block of uniform numbers ``u`` that the caller takes from the
environment's own generator, so one seed gives one layout whatever the batch around it. The
samplers are compiled (numba) because a batch of 256 environments resets several of them on
every step: a scenario's ``draw`` places one agent from four uniforms, and the compiled
rejection loop :func:`_place` (the same for every scenario) redraws what ``draw`` rejects or
what lands closer than ``min_spacing`` to an agent already placed. The robot is put on one
of the sampled start-goal pairs chosen at random and swapped to index 0.

* ``circle_interaction``: evenly spaced on a circle of radius ``R``, angle jitter ±5°,
  radius jitter ±0.2 m, goal = antipode.
* ``circle_crossing``: start angles uniform on the circle (``min_spacing`` apart), goal =
  antipode ± 0.5 m per coordinate (goals ``min_spacing`` apart too).
* ``random``: starts and goals uniform in a ``square_size`` square centred on the origin,
  ``min_spacing`` apart, start-goal distance >= 4 m.

Scenes with walls (``docs/decisions.md``, Obstacles): each is closed by four walls around a
``square_size`` square (wall ends never offer a way round), walls are thin segments.

* ``corridor``: a :data:`CORRIDOR_WIDTH` corridor along x; half the agents start in its
  left end and walk to its right end, half the other way (two opposing flows).
* ``doorway``: a wall across the room at x = 0 with a :data:`DOOR_WIDTH` gap at its middle;
  half the agents start left of it and walk to the right side, half the other way.
* ``room``: starts and goals uniform in the room (as ``random``), clear of the walls and of
  four square columns at ``(±c, ±c)``, ``c = square_size / 4``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from sinrl.plugins import add_entry, declare, get_entry
from sinrl.plugins import load as plugin_load
from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.obstacles import as_polygon, vertex_count
from sinrl.sim.recorded import (
    SCENES,
    heading_to,
    last_positions,
    load_scene,
    sample_episode,
    track_speeds,
)

if TYPE_CHECKING:
    from sinrl.sim.config import SimConfig, VariationConfig

ANGLE_JITTER = math.radians(5.0)
RADIUS_JITTER = 0.2
GOAL_JITTER = 0.5
MIN_START_GOAL = 4.0
MAX_TRIES = 1000
#: uniforms one ``draw`` may read (``u[c:c + 4]``)
DRAW_UNIFORMS = 4
#: where absent humans stand (metres from the origin, 100 m apart from each other): farther
#: than any neighbour distance, interaction radius or observation reaches
PARK = 1.0e4
PARK_SPACING = 100.0
#: where ``respawn=True`` sends a human that reached its goal: the antipode of where it
#: stands, or the goal of a freshly drawn layout's robot
RESPAWN_RULES = ("antipode", "resample")


@dataclass(frozen=True)
class Scenario:
    """One scenario: the whole of what the simulator needs to know about it.

    Attributes:
        name: the scenario's name (``--scenario``; its Gymnasium id is derived from it).
        summary: one line for the help texts and the docs.
        agents: default agent count ``N`` (robot + humans).
        draw: a numba function ``draw(i, n, u, c, circle_radius, square_size) -> (sx, sy, gx,
            gy, ok)``: agent ``i`` of ``n``'s start and goal from the uniforms ``u[c:c + 4]``;
            ``ok = False`` rejects the draw (it is redrawn from the next four).
        spaced: whether starts and goals must be ``min_spacing`` apart (``draw`` spaces its
            agents itself when not).
        arena: ``arena(config) -> config`` with the arena grown for ``config.agents`` agents
            and never shrunk (the density sweep's :func:`fitted_arena`).
        respawn: one of :data:`RESPAWN_RULES`.
        obstacles: ``obstacles(config) -> polygons``: the scenario's static obstacles for a
            config (walls, columns; ``(k, 2)`` vertex arrays in RVO2's convention,
            :mod:`sinrl.sim.obstacles`); ``None``: open floor. ``draw`` must place starts and
            goals clear of them.
        recorded: the name of a recorded scene (:mod:`sinrl.sim.recorded`): its layouts
            come from the recording (the robot's trip, every pedestrian's track) instead of
            ``draw``, and its humans carry their tracks for the ``replay`` models.
    """

    name: str
    summary: str
    agents: int
    draw: Callable
    spaced: bool
    arena: Callable[[SimConfig], SimConfig]
    respawn: str = "antipode"
    obstacles: Callable[[SimConfig], Sequence[np.ndarray]] | None = None
    recorded: str | None = None

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("_", "").isalnum():
            raise ValueError(f"scenario name must be letters, digits and '_', got {self.name!r}")
        if isinstance(self.agents, bool) or not isinstance(self.agents, int) or self.agents < 1:
            raise ValueError(f"scenario {self.name!r}: agents must be an integer >= 1, got "
                             f"{self.agents!r}")
        if self.respawn not in RESPAWN_RULES:
            raise ValueError(f"scenario {self.name!r}: unknown respawn rule {self.respawn!r}; "
                             f"valid choices: {', '.join(RESPAWN_RULES)}")
        if self.obstacles is not None and not callable(self.obstacles):
            raise ValueError(f"scenario {self.name!r}: obstacles must be a function of the "
                             "config")
        for name in ("draw", "arena"):
            if not callable(getattr(self, name)):
                raise ValueError(f"scenario {self.name!r}: {name} must be a function")
        if not hasattr(self.draw, "py_func"):  # the compiled placer calls it
            raise ValueError(f"scenario {self.name!r}: draw must be compiled with "
                             "numba.njit (docs/extending.md)")


@dataclass
class Layout:
    """One episode's layout for ``n`` agents (robot at index 0).

    Attributes:
        start, goal: ``(n, 2)`` positions in metres.
        v_pref: ``(n,)`` preferred speeds (the robot's too).
        proxemic: ``(n,)`` proxemic radii measured from the body edge (0 for the robot).
        awareness: ``(n,)`` each human's share of the avoidance toward the robot
            (:mod:`sinrl.sim.awareness`; 0.5 for the robot, unused).
        heading: the robot's initial heading (rad; toward its goal unless varied).
        present: ``(n,)`` whether each agent takes part (absent humans are parked at
            :data:`PARK`, see :class:`~sinrl.sim.config.VariationConfig`).
        obstacles: the episode's static obstacles, ``(k, 2)`` polygons
            (:mod:`sinrl.sim.obstacles`).
        track: ``(n, S + 1, 2)`` every agent's recorded positions at the episode's steps
            (NaN: not in the scene then; the robot's row is NaN), or ``None`` outside the
            recorded scenes.
    """

    start: np.ndarray
    goal: np.ndarray
    v_pref: np.ndarray
    proxemic: np.ndarray
    awareness: np.ndarray
    heading: float
    present: np.ndarray
    obstacles: tuple[np.ndarray, ...] = ()
    track: np.ndarray | None = None


@njit(cache=True)
def _far_enough(points, count, x, y, min_sq):
    for k in range(count):
        dx, dy = points[k, 0] - x, points[k, 1] - y
        if dx * dx + dy * dy < min_sq:
            return False
    return True


@njit  # not cached: numba's cache index cannot hold a function-typed argument across
def _place(draw, spaced, n, u, circle_r, square, spacing, start, goal):  # processes
    """Fill ``start``/``goal`` ``(n, 2)`` by ``draw`` from the uniforms ``u``; returns how
    many were used, -1 when ``u`` ran out, -2 when an agent could not be placed (compiled
    once per process and scenario, ~0.2 s; the draws themselves are cached)."""
    c = 0
    m = u.shape[0]
    min_sq = spacing * spacing
    for i in range(n):
        placed = False
        for _ in range(MAX_TRIES):
            if c + DRAW_UNIFORMS > m:
                return -1
            sx, sy, gx, gy, ok = draw(i, n, u, c, circle_r, square)
            c += DRAW_UNIFORMS
            if ok and (not spaced or (_far_enough(start, i, sx, sy, min_sq)
                                      and _far_enough(goal, i, gx, gy, min_sq))):
                placed = True
                break
        if not placed:
            return -2
        start[i, 0], start[i, 1], goal[i, 0], goal[i, 1] = sx, sy, gx, gy
    return c


@njit(cache=True)
def draw_circle_interaction(i, n, u, c, circle_r, square):
    """Evenly spaced on the circle, angle and radius jittered; goal = antipode."""
    ang = 2.0 * math.pi * i / n + ANGLE_JITTER * (2.0 * u[c] - 1.0)
    rad = circle_r + RADIUS_JITTER * (2.0 * u[c + 1] - 1.0)
    sx, sy = rad * math.cos(ang), rad * math.sin(ang)
    return sx, sy, -sx, -sy, True


@njit(cache=True)
def draw_circle_crossing(i, n, u, c, circle_r, square):
    """Uniform on the circle; goal = antipode jittered per coordinate."""
    ang = 2.0 * math.pi * u[c]
    sx, sy = circle_r * math.cos(ang), circle_r * math.sin(ang)
    gx = -sx + GOAL_JITTER * (2.0 * u[c + 1] - 1.0)
    gy = -sy + GOAL_JITTER * (2.0 * u[c + 2] - 1.0)
    return sx, sy, gx, gy, True


@njit(cache=True)
def draw_random(i, n, u, c, circle_r, square):
    """Start and goal uniform in the square, at least :data:`MIN_START_GOAL` apart."""
    half = 0.5 * square
    sx, sy = square * u[c] - half, square * u[c + 1] - half
    gx, gy = square * u[c + 2] - half, square * u[c + 3] - half
    return sx, sy, gx, gy, (sx - gx) ** 2 + (sy - gy) ** 2 >= MIN_START_GOAL**2


#: the walled scenes' sizes (metres): corridor width, door gap, column side, and how far
#: starts and goals keep from any wall
CORRIDOR_WIDTH = 3.0
DOOR_WIDTH = 1.5
COLUMN_SIDE = 0.8
WALL_MARGIN = 0.5
#: the share of the corridor's / room's length its start and goal areas take at each end
END_AREA = 0.35


@njit(cache=True)
def draw_corridor(i, n, u, c, circle_r, square):
    """Even agents start at the left end and walk to the right end, odd ones the reverse."""
    half = 0.5 * square - WALL_MARGIN
    area = END_AREA * square
    y_half = 0.5 * CORRIDOR_WIDTH - WALL_MARGIN
    sx = -half + area * u[c]
    gx = half - area * u[c + 1]
    sy, gy = y_half * (2.0 * u[c + 2] - 1.0), y_half * (2.0 * u[c + 3] - 1.0)
    if i % 2 == 1:
        sx, gx = -sx, -gx
    return sx, sy, gx, gy, True


@njit(cache=True)
def draw_doorway(i, n, u, c, circle_r, square):
    """Even agents start left of the dividing wall and go right of it, odd ones the reverse;
    starts and goals keep :data:`WALL_MARGIN` + 1 m from the dividing wall."""
    half = 0.5 * square - WALL_MARGIN
    depth = half - 1.0 - WALL_MARGIN
    sx = -(1.0 + WALL_MARGIN) - depth * u[c]
    gx = (1.0 + WALL_MARGIN) + depth * u[c + 1]
    sy, gy = half * (2.0 * u[c + 2] - 1.0), half * (2.0 * u[c + 3] - 1.0)
    if i % 2 == 1:
        sx, gx = -sx, -gx
    return sx, sy, gx, gy, True


@njit(cache=True)
def _clear_of_columns(x, y, square):
    at = 0.25 * square
    reach = 0.5 * COLUMN_SIDE + WALL_MARGIN
    return abs(abs(x) - at) >= reach or abs(abs(y) - at) >= reach


@njit(cache=True)
def draw_room(i, n, u, c, circle_r, square):
    """Start and goal uniform in the room, clear of its walls and columns, at least
    :data:`MIN_START_GOAL` apart."""
    half = 0.5 * square - WALL_MARGIN
    sx, sy = half * (2.0 * u[c] - 1.0), half * (2.0 * u[c + 1] - 1.0)
    gx, gy = half * (2.0 * u[c + 2] - 1.0), half * (2.0 * u[c + 3] - 1.0)
    ok = ((sx - gx) ** 2 + (sy - gy) ** 2 >= MIN_START_GOAL**2
          and _clear_of_columns(sx, sy, square) and _clear_of_columns(gx, gy, square))
    return sx, sy, gx, gy, ok


def _box(half_x: float, half_y: float) -> list[np.ndarray]:
    """Four thin walls around ``[-half_x, half_x] x [-half_y, half_y]``."""
    corners = [(-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y)]
    return [np.array([corners[k], corners[(k + 1) % 4]]) for k in range(4)]


def corridor_walls(config: SimConfig) -> list[np.ndarray]:
    """The corridor: ``square_size`` long, :data:`CORRIDOR_WIDTH` wide, closed at its ends."""
    return _box(0.5 * config.square_size, 0.5 * CORRIDOR_WIDTH)


def doorway_walls(config: SimConfig) -> list[np.ndarray]:
    """The room's four walls and the dividing wall at x = 0 with its door."""
    half = 0.5 * config.square_size
    door = 0.5 * DOOR_WIDTH
    return [*_box(half, half), np.array([[0.0, door], [0.0, half]]),
            np.array([[0.0, -half], [0.0, -door]])]


def room_walls(config: SimConfig) -> list[np.ndarray]:
    """The room's four walls and four square columns (counter-clockwise)."""
    at, h = 0.25 * config.square_size, 0.5 * COLUMN_SIDE
    square = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    columns = [square + (sx * at, sy * at) for sx in (-1, 1) for sy in (-1, 1)]
    return [*_box(0.5 * config.square_size, 0.5 * config.square_size), *columns]


def _circle_for(per_agent: float) -> Callable[[SimConfig], SimConfig]:
    """Arena rule: a circle with at least ``per_agent x min_spacing`` of radius per agent."""
    def arena(config: SimConfig) -> SimConfig:
        need = config.agents * config.min_spacing * per_agent
        return replace(config, circle_radius=max(config.circle_radius, need))
    return arena


def _corridor_arena(config: SimConfig) -> SimConfig:
    """Arena rule: a corridor long enough for half the agents in each end area, 1.6
    ``min_spacing^2`` each (random placement jams well before a lattice's 1; 8 agents fit
    the default 10 m)."""
    width = CORRIDOR_WIDTH - 2.0 * WALL_MARGIN
    need = math.ceil(config.agents / 2) * 1.6 * config.min_spacing**2 / (END_AREA * width)
    return replace(config, square_size=max(config.square_size, need))


def _square_arena(config: SimConfig) -> SimConfig:
    """Arena rule: a square of ``(2 sqrt(N) min_spacing)^2`` or more."""
    need = 2.0 * math.sqrt(config.agents) * config.min_spacing
    return replace(config, square_size=max(config.square_size, need))


#: every scenario by name (:func:`register` adds one; a plug-in package declares an entry
#: point in :data:`PLUGIN_GROUP`)
SCENARIOS: dict[str, Scenario] = {}
PLUGIN_GROUP = "sinrl.scenarios"


def register(scenario: Scenario, replace_entry: bool = False) -> Scenario:
    """Add ``scenario`` to :data:`SCENARIOS` (``replace_entry`` one of the same name)."""
    return add_entry(SCENARIOS, scenario, Scenario, "scenario", replace_entry)


def unregister(name: str) -> None:
    """Remove an entry (tests that register a throwaway scenario clean up with this)."""
    SCENARIOS.pop(name, None)


def get_scenario(name: str) -> Scenario:
    """The registry entry of ``name``; an unknown name is a ``ValueError`` listing them."""
    return get_entry(SCENARIOS, name, "scenario")


def scenario_obstacles(config: SimConfig) -> tuple[np.ndarray, ...]:
    """The static obstacles of ``config.scenario`` under ``config`` (``()``: open floor; made
    once per config, every reset shares them: they are never written)."""
    try:
        return _obstacles_of(config)
    except TypeError:  # an unhashable config (a custom awareness mix): made anew
        return _obstacles_of.__wrapped__(config)


@lru_cache(maxsize=64)
def _obstacles_of(config: SimConfig) -> tuple[np.ndarray, ...]:
    scenario = get_scenario(config.scenario)
    if scenario.recorded is not None:
        return load_scene(scenario.recorded).walls
    make = scenario.obstacles
    return () if make is None else tuple(as_polygon(p) for p in make(config))


def track_capacity(config: SimConfig) -> int:
    """Recorded positions one agent of ``config`` holds (``time_limit + 1`` in a recorded
    scene, else 0)."""
    return config.time_limit + 1 if get_scenario(config.scenario).recorded else 0


def obstacle_capacity(config: SimConfig) -> tuple[int, int]:
    """Obstacle vertices and polygons one environment of ``config`` holds (the state's
    ``V`` and ``P``)."""
    polygons = scenario_obstacles(config)
    return vertex_count(polygons), len(polygons)


def sample_layout(config: SimConfig, rng: np.random.Generator) -> Layout:
    """Draw one layout for ``config.agents`` agents of ``config.scenario`` from ``rng``.

    Raises:
        ValueError: if the scenario cannot place that many agents ``min_spacing`` apart.
    """
    n = config.agents
    start, goal = np.empty((n, 2)), np.empty((n, 2))
    scenario = get_scenario(config.scenario)
    if scenario.recorded is not None:
        return recorded_layout(config, rng)
    size = 64 * n
    for _ in range(8):
        u = rng.random(size)
        used = _place(scenario.draw, scenario.spaced, n, u, config.circle_radius,
                      config.square_size, config.min_spacing, start, goal)
        if used != -1:  # placed, or cannot be placed: more uniforms would not help
            break
        size *= 8
    if used < 0:
        raise ValueError(
            f"scenario {config.scenario!r} cannot place {n} agents {config.min_spacing} m apart "
            f"(circle_radius={config.circle_radius}, square_size={config.square_size}); "
            "use fewer agents, a larger arena or a smaller min_spacing")
    extra = rng.random(2 * n + 1)
    lo, hi = config.v_pref_range
    v_pref = lo + (hi - lo) * extra[:n]
    plo, phi = config.proxemic_range
    proxemic = plo + (phi - plo) * extra[n:2 * n]
    robot = min(int(extra[2 * n] * n), n - 1)
    order = np.arange(n)
    order[[0, robot]] = order[[robot, 0]]
    proxemic[robot] = 0.0
    awareness = config.awareness_mix.sample(rng, n)  # last: constant mixes draw nothing
    awareness[robot] = RECIPROCAL
    start, goal, v_pref = start[order], goal[order], v_pref[order]
    to_goal = goal[0] - start[0]
    layout = Layout(start, goal, v_pref, proxemic[order], awareness[order],
                    float(np.arctan2(to_goal[1], to_goal[0])), np.ones(n, np.bool_),
                    scenario_obstacles(config))
    variation = config.variation
    if variation.active and rng.random() < variation.share:  # no draw when inactive
        vary(layout, variation, rng, config.min_spacing)
    return layout


def recorded_layout(config: SimConfig, rng: np.random.Generator) -> Layout:
    """One episode of a recorded scene (:func:`sinrl.sim.recorded.sample_episode`): the
    robot on its trip, each human slot on its pedestrians' tracks (absent ones parked at
    :data:`PARK` until they enter), their speeds as recorded, their proxemic radii and
    awareness drawn as in every scenario."""
    n = config.agents
    scene = load_scene(get_scenario(config.scenario).recorded)
    start_0, goal_0, tracks = sample_episode(scene, rng, config.time_limit, config.dt, n - 1)
    # agent i waits at PARK + i PARK_SPACING, where the replay models park it too
    park = np.stack([PARK + PARK_SPACING * np.arange(1, n), np.full(n - 1, PARK)], axis=1)
    first = tracks[:, 0]
    present = np.concatenate([[True], np.isfinite(first[:, 0])])
    ends = last_positions(tracks)
    start = np.concatenate([start_0[None], np.where(np.isfinite(first), first, park)])
    goal = np.concatenate([goal_0[None], np.where(np.isfinite(ends), ends, park)])
    extra = rng.random(n + 1)
    lo, hi = config.v_pref_range
    v_pref = np.concatenate([[lo + (hi - lo) * extra[0]],
                             track_speeds(tracks, config.dt, hi)])
    plo, phi = config.proxemic_range
    proxemic = plo + (phi - plo) * extra[1:]
    proxemic[0] = 0.0
    awareness = config.awareness_mix.sample(rng, n)
    awareness[0] = RECIPROCAL
    track = np.concatenate([np.full((1, *tracks.shape[1:]), np.nan), tracks])
    return Layout(start, goal, v_pref, proxemic, awareness, heading_to(start_0, goal_0),
                  present, scene.walls, track)


def vary(layout: Layout, variation: VariationConfig, rng: np.random.Generator,
         spacing: float) -> None:
    """Apply one draw of ``variation`` to ``layout`` in place (humans at indices 1..;
    ``spacing``: the scenario's ``min_spacing``, for humans standing on their paths)."""
    n_humans = len(layout.start) - 1
    lo = math.ceil(variation.crowd[0] * n_humans - 1e-9)
    hi = max(math.floor(variation.crowd[1] * n_humans + 1e-9), lo)
    present = int(rng.integers(lo, hi + 1))
    if variation.alone > 0.0 and rng.random() < variation.alone:  # no draw when 0
        present = 0
    absent = 1 + rng.permutation(n_humans)[present:]
    a, b = variation.heading
    turn = (a + (b - a) * rng.random()) * (1.0 if rng.random() < 0.5 else -1.0)
    layout.heading = float(np.arctan2(np.sin(layout.heading + turn),
                                      np.cos(layout.heading + turn)))
    if variation.human_speed is not None:
        s_lo, s_hi = variation.human_speed
        layout.v_pref[1:] = s_lo + (s_hi - s_lo) * rng.random(n_humans)
    standing = rng.random(n_humans) < variation.standing
    for k, i in enumerate(np.sort(absent)):
        layout.present[i] = False
        layout.start[i] = layout.goal[i] = (PARK + PARK_SPACING * k, PARK)
    if variation.standing_at == "path":  # extra draws in this mode only
        _stand_on_paths(layout, 1 + np.flatnonzero(standing & layout.present[1:]), spacing,
                        rng)
    layout.goal[1:][standing] = layout.start[1:][standing]


def _stand_on_paths(layout: Layout, humans: np.ndarray, spacing: float,
                    rng: np.random.Generator) -> None:
    """Move each of ``humans`` to a uniform point of its start-goal path, ``spacing`` from
    the robot's start and goal and from every other human's start (a human with no such
    point in :data:`MAX_TRIES` draws keeps its start). A human standing on the robot's goal
    would make the episode unwinnable for any policy: the ORCA robot timed out on 10 % of
    circle crossing's episodes with every human standing at its start
    (``docs/generalization.md``)."""
    for i in humans:
        others = np.arange(len(layout.start)) != i
        avoid = np.concatenate([layout.goal[:1], layout.start[others]])
        a, b = layout.start[i].copy(), layout.goal[i]
        for t in rng.random(MAX_TRIES):
            x, y = a + t * (b - a)
            if _far_enough(avoid, len(avoid), x, y, spacing * spacing):
                layout.start[i] = (x, y)
                break


def fitted_arena(config: SimConfig) -> SimConfig:
    """``config`` with an arena grown where ``config.agents`` need it, never shrunk (the
    scenario's ``arena`` rule).

    Random sequential placement jams near 75 % of a circle's length, so ``circle_crossing``
    keeps at least twice ``min_spacing`` of circumference per agent
    (``R >= N min_spacing / pi``); ``circle_interaction`` spaces its agents evenly
    (``R >= N min_spacing / (2 pi)``); ``random`` keeps a square of ``(2 sqrt(N)
    min_spacing)^2`` or more. The density sweep of ``sinrl report`` uses it (8 -> 20 agents:
    4 m -> 6.4 m on circle_crossing).
    """
    return get_scenario(config.scenario).arena(config)


register(Scenario("circle_interaction", "agents evenly spaced on a circle, each heading to "
                  "its antipode", 8, draw_circle_interaction, False, _circle_for(0.5 / math.pi)))
register(Scenario("circle_crossing", "agents at random on a circle, each heading near its "
                  "antipode", 8, draw_circle_crossing, True, _circle_for(1.0 / math.pi)))
register(Scenario("random", "random starts and goals in a square", 10, draw_random, True,
                  _square_arena, respawn="resample"))
register(Scenario("corridor", "two opposing flows along a walled corridor", 8, draw_corridor,
                  True, _corridor_arena, obstacles=corridor_walls))
register(Scenario("doorway", "a crowd passing both ways through a door in a wall", 8,
                  draw_doorway, True, _square_arena, obstacles=doorway_walls))
register(Scenario("room", "random starts and goals in a walled room with columns", 10,
                  draw_room, True, _square_arena, obstacles=room_walls))


def _recorded_slots() -> dict[str, int]:
    """Human slots per recorded scene, as the converter measured them (cheap at import)."""
    text = resources.files("sinrl").joinpath("data/ethucy/SOURCES.json").read_text()
    return json.loads(text)["slots"]


def _keep(config: SimConfig) -> SimConfig:
    return config


for _name, _slots in _recorded_slots().items():
    if _name in SCENES:
        register(Scenario(_name, f"ETH/UCY {_name}: pedestrians on their recorded paths",
                          1 + _slots, draw_random, False, _keep, recorded=_name))


def load_plugins() -> list[str]:
    """Register the scenarios of every installed plug-in of :data:`PLUGIN_GROUP` not loaded
    yet (``import sinrl`` does it once, :func:`sinrl.plugins.load`)."""
    return plugin_load(PLUGIN_GROUP)


_PLUGINS = declare(PLUGIN_GROUP, Scenario, register).loaded
