"""The three scenarios of the paper: start, goal and per-agent parameters
(``docs/decisions.md``, Scenarios).

Every layout is drawn from a block of uniform numbers ``u`` that the caller takes from the
environment's own generator, so one seed gives one layout whatever the batch around it. The
samplers are compiled (numba) because a batch of 256 environments resets several of them on
every step. The robot is put on one of the sampled start-goal pairs chosen at random and
swapped to index 0.

* ``circle_interaction``: evenly spaced on a circle of radius ``R``, angle jitter ±5°,
  radius jitter ±0.2 m, goal = antipode.
* ``circle_crossing``: start angles uniform on the circle (``min_spacing`` apart), goal =
  antipode ± 0.5 m per coordinate (goals ``min_spacing`` apart too).
* ``random``: starts and goals uniform in a ``square_size`` square centred on the origin,
  ``min_spacing`` apart, start-goal distance >= 4 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.config import SCENARIOS, SimConfig, VariationConfig

SCENARIO_CODES = {name: code for code, name in enumerate(SCENARIOS)}
ANGLE_JITTER = math.radians(5.0)
RADIUS_JITTER = 0.2
GOAL_JITTER = 0.5
MIN_START_GOAL = 4.0
MAX_TRIES = 1000
#: where absent humans stand (metres from the origin, 100 m apart from each other): farther
#: than any neighbour distance, interaction radius or observation reaches
PARK = 1.0e4
PARK_SPACING = 100.0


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
    """

    start: np.ndarray
    goal: np.ndarray
    v_pref: np.ndarray
    proxemic: np.ndarray
    awareness: np.ndarray
    heading: float
    present: np.ndarray


@njit(cache=True)
def _far_enough(points, count, x, y, min_sq):
    for k in range(count):
        dx, dy = points[k, 0] - x, points[k, 1] - y
        if dx * dx + dy * dy < min_sq:
            return False
    return True


@njit(cache=True)
def _sample(code, n, u, circle_r, square, spacing, start, goal):
    """Fill ``start``/``goal`` from the uniforms ``u``; returns how many were used or -1."""
    c = 0
    m = u.shape[0]
    min_sq = spacing * spacing
    for i in range(n):
        placed = False
        for _ in range(MAX_TRIES):
            if c + 4 > m:
                return -1
            if code == 0:
                ang = 2.0 * math.pi * i / n + ANGLE_JITTER * (2.0 * u[c] - 1.0)
                rad = circle_r + RADIUS_JITTER * (2.0 * u[c + 1] - 1.0)
                sx, sy = rad * math.cos(ang), rad * math.sin(ang)
                gx, gy = -sx, -sy
            elif code == 1:
                ang = 2.0 * math.pi * u[c]
                sx, sy = circle_r * math.cos(ang), circle_r * math.sin(ang)
                gx = -sx + GOAL_JITTER * (2.0 * u[c + 1] - 1.0)
                gy = -sy + GOAL_JITTER * (2.0 * u[c + 2] - 1.0)
            elif code == 2:
                half = 0.5 * square
                sx, sy = square * u[c] - half, square * u[c + 1] - half
                gx, gy = square * u[c + 2] - half, square * u[c + 3] - half
            else:
                return -3  # a scenario without a branch here: an error, never a fallback
            c += 4
            if code == 2 and (sx - gx) ** 2 + (sy - gy) ** 2 < MIN_START_GOAL**2:
                continue
            if code == 0 or (_far_enough(start, i, sx, sy, min_sq)
                             and _far_enough(goal, i, gx, gy, min_sq)):
                placed = True
                break
        if not placed:
            return -2
        start[i, 0], start[i, 1], goal[i, 0], goal[i, 1] = sx, sy, gx, gy
    return c


def sample_layout(config: SimConfig, rng: np.random.Generator) -> Layout:
    """Draw one layout for ``config.agents`` agents of ``config.scenario`` from ``rng``.

    Raises:
        ValueError: if the scenario cannot place that many agents ``min_spacing`` apart.
    """
    n = config.agents
    start, goal = np.empty((n, 2)), np.empty((n, 2))
    code = SCENARIO_CODES[config.scenario]
    size = 64 * n
    for _ in range(8):
        u = rng.random(size)
        used = _sample(code, n, u, config.circle_radius, config.square_size,
                       config.min_spacing, start, goal)
        if used == -3:
            raise ValueError(f"scenario {config.scenario!r} has no layout sampler (add its "
                             "branch to sinrl.sim.scenarios._sample, docs/extending.md)")
        if used == -2:
            break
        if used >= 0:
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
                    float(np.arctan2(to_goal[1], to_goal[0])), np.ones(n, np.bool_))
    variation = config.variation
    if variation.active and rng.random() < variation.share:  # no draw when inactive
        vary(layout, variation, rng)
    return layout


def vary(layout: Layout, variation: VariationConfig, rng: np.random.Generator) -> None:
    """Apply one draw of ``variation`` to ``layout`` in place (humans at indices 1..)."""
    n_humans = len(layout.start) - 1
    lo = math.ceil(variation.crowd[0] * n_humans - 1e-9)
    hi = max(math.floor(variation.crowd[1] * n_humans + 1e-9), lo)
    present = int(rng.integers(lo, hi + 1))
    absent = 1 + rng.permutation(n_humans)[present:]
    a, b = variation.heading
    turn = (a + (b - a) * rng.random()) * (1.0 if rng.random() < 0.5 else -1.0)
    layout.heading = float(np.arctan2(np.sin(layout.heading + turn),
                                      np.cos(layout.heading + turn)))
    if variation.human_speed is not None:
        s_lo, s_hi = variation.human_speed
        layout.v_pref[1:] = s_lo + (s_hi - s_lo) * rng.random(n_humans)
    standing = rng.random(n_humans) < variation.standing
    layout.goal[1:][standing] = layout.start[1:][standing]
    for k, i in enumerate(np.sort(absent)):
        layout.present[i] = False
        layout.start[i] = layout.goal[i] = (PARK + PARK_SPACING * k, PARK)


def fitted_arena(config: SimConfig) -> SimConfig:
    """``config`` with an arena grown where ``config.agents`` need it, never shrunk.

    Random sequential placement jams near 75 % of a circle's length, so ``circle_crossing``
    keeps at least twice ``min_spacing`` of circumference per agent
    (``R >= N min_spacing / pi``); ``circle_interaction`` spaces its agents evenly
    (``R >= N min_spacing / (2 pi)``); ``random`` keeps a square of ``(2 sqrt(N)
    min_spacing)^2`` or more. The density sweep of ``sinrl report`` uses it (8 -> 20 agents:
    4 m -> 6.4 m on circle_crossing).
    """
    n, s = config.agents, config.min_spacing
    if config.scenario == "circle_crossing":
        return replace(config, circle_radius=max(config.circle_radius, n * s / math.pi))
    if config.scenario == "circle_interaction":
        return replace(config, circle_radius=max(config.circle_radius, n * s / (2 * math.pi)))
    if config.scenario == "random":
        return replace(config, square_size=max(config.square_size, 2.0 * math.sqrt(n) * s))
    raise ValueError(f"scenario {config.scenario!r} has no arena rule in fitted_arena")
