"""The socially integrated reward ``R_t = R_Nav + R_SA`` (paper Appendix B;
``docs/decisions.md``, Reward).

``R_Nav`` is exactly one of: ``+R_g`` on goal, ``-R_c`` on collision (with a human or an
obstacle), ``-R_time`` on timeout,
otherwise ``+R_gd1 |Δd_g|`` when the robot got closer to its goal and ``-R_gd2 |Δd_g|`` when
it got farther. ``R_SA = (1/M) Σ_i λ R_i`` over the ``M`` humans whose centre is closer than
``r_SI`` to the robot's centre (0 when ``M = 0``), with
``R_i = -R_v ||v_i - v_0|| - R_prox [gap_0i < r_prox_i]`` and ``gap`` edge to edge; it is added
on every step, terminal steps included. Every term is returned separately; they sum to the
reward.

Two terms beyond the paper, 0 in its preset (``REWARD_PRESETS["paper"]``, the default, bit
for bit the paper's reward): ``time`` costs ``R_t`` on every step, and ``proxemic_entry``
costs ``R_e`` each time the robot enters a human's proxemic zone (an entry, as the metrics'
PV counts, instead of every step inside). The ``navigation`` preset prices time and makes
progress path-independent (docs/training.md, "Through the crowd").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numba import njit, prange

from sinrl.configs import check_mapping, check_range, check_types, from_mapping
from sinrl.plugins import add_entry, declare
from sinrl.sim.dynamics import COLLISION, GOAL, OBSTACLE, TIMEOUT
from sinrl.sim.state import CrowdState

TERMS = ("goal", "collision", "timeout", "progress", "retreat", "social_velocity",
         "social_proxemic", "time", "proxemic_entry")


@dataclass(frozen=True)
class RewardTerm:
    """A reward term beyond the built-in :data:`TERMS` (``docs/extending.md``).

    Attributes:
        name: its column in the reward terms and its key in ``reward.extra``.
        summary: one line for the docs.
        value: ``(prev_goal_dist (E,), state, events (E,), entries (E,)) -> (E,)``: the term
            before its weight (a cost negative), from the state after the step.
    """

    name: str
    summary: str
    value: Callable[[np.ndarray, CrowdState, np.ndarray, np.ndarray], np.ndarray]


#: registered terms beyond :data:`TERMS`, in their columns' order after them
EXTRA_TERMS: dict[str, RewardTerm] = {}
#: the entry-point group of third-party reward terms (a callable returning a RewardTerm)
PLUGIN_GROUP = "sinrl.reward_terms"


def register_term(term: RewardTerm, replace_entry: bool = False) -> RewardTerm:
    """Add ``term`` after the built-in terms (a name of :data:`TERMS` is refused)."""
    if term.name in TERMS:
        raise ValueError(f"reward term {term.name!r} is a built-in one")
    return add_entry(EXTRA_TERMS, term, RewardTerm, "reward term", replace_entry)


def term_names() -> tuple[str, ...]:
    """Every term's name in column order: :data:`TERMS`, then the registered ones."""
    return (*TERMS, *EXTRA_TERMS)


declare(PLUGIN_GROUP, RewardTerm, register_term)


@dataclass(frozen=True)
class RewardConfig:
    """Reward constants (paper's Table "PPO Hyperparameters and Rewards"; ``r_si``, ``lam``: PD)."""

    goal: float = 4.0
    collision: float = 4.0
    timeout: float = 4.0
    progress: float = 0.1
    retreat: float = 0.2
    velocity: float = 0.058
    proxemic: float = 1.1
    lam: float = 1.0
    r_si: float = 2.0
    time: float = 0.0
    proxemic_entry: float = 0.0
    #: the weights of registered terms beyond the built-in ones (:func:`register_term`)
    extra: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        extra = check_mapping(self.extra, "reward.extra")
        object.__setattr__(self, "extra", dict(extra))
        check_types(self, "reward")
        for name, value in asdict(self).items():
            if name != "extra":
                check_range(f"reward.{name}", value, 0.0)
        for name, value in self.extra.items():
            if name not in EXTRA_TERMS:
                known = ", ".join(EXTRA_TERMS) or "none (sinrl.envs.reward.register_term adds one)"
                raise ValueError(f"unknown reward.extra term {name!r}; registered: {known}")
            check_range(f"reward.extra.{name}", value, 0.0)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RewardConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "reward")


@njit(cache=True, parallel=True)
def _terms(prev_goal_dist, pos, vel, goal, radius, proxemic, events, entries, c, out):
    for e in prange(pos.shape[0]):
        gx, gy = goal[e, 0, 0] - pos[e, 0, 0], goal[e, 0, 1] - pos[e, 0, 1]
        delta = prev_goal_dist[e] - math.sqrt(gx * gx + gy * gy)
        out[e, :] = 0.0
        ev = events[e]
        if ev == GOAL:
            out[e, 0] = c[0]
        elif ev == COLLISION or ev == OBSTACLE:
            out[e, 1] = -c[1]
        elif ev == TIMEOUT:
            out[e, 2] = -c[2]
        elif delta > 0.0:
            out[e, 3] = c[3] * delta
        elif delta < 0.0:
            out[e, 4] = c[4] * delta
        count, speed_sum, violations = 0, 0.0, 0
        for j in range(1, pos.shape[1]):
            dx, dy = pos[e, j, 0] - pos[e, 0, 0], pos[e, j, 1] - pos[e, 0, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d < c[8]:
                count += 1
                ux, uy = vel[e, j, 0] - vel[e, 0, 0], vel[e, j, 1] - vel[e, 0, 1]
                speed_sum += math.sqrt(ux * ux + uy * uy)
                if d - radius[e, 0] - radius[e, j] < proxemic[e, j]:
                    violations += 1
        if count > 0:
            out[e, 5] = -c[5] * c[7] * speed_sum / count
            out[e, 6] = -c[6] * c[7] * violations / count
        out[e, 7] = -c[9]
        out[e, 8] = -c[10] * entries[e]


def reward_terms(prev_goal_dist: np.ndarray, state: CrowdState, events: np.ndarray,
                 config: RewardConfig, entries: np.ndarray | None = None) -> np.ndarray:
    """Every term of the reward as ``(E, len(term_names()))`` float64; row sums are ``R_t``.

    Args:
        prev_goal_dist: ``(E,)`` robot-goal distance before the step.
        state: the state after the step (velocities are the step's).
        events: ``(E,)`` events of the step (:data:`sinrl.sim.EVENT_NAMES` indices).
        entries: ``(E,)`` proxemic zones the robot entered in the step (the growth of
            ``state.pv_count``; ``None``: none).
    """
    c = np.array([config.goal, config.collision, config.timeout, config.progress,
                  config.retreat, config.velocity, config.proxemic, config.lam, config.r_si,
                  config.time, config.proxemic_entry])
    out = np.empty((state.n_envs, len(TERMS)))
    if entries is None:
        entries = np.zeros(state.n_envs, np.int64)
    entries = np.asarray(entries, dtype=np.int64)
    _terms(prev_goal_dist, state.pos, state.vel, state.goal, state.radius, state.proxemic,
           events, entries, c, out)
    if not EXTRA_TERMS:
        return out
    extra = [config.extra.get(name, 0.0) * np.asarray(term.value(prev_goal_dist, state, events,
                                                                 entries), dtype=np.float64)
             for name, term in EXTRA_TERMS.items()]
    return np.concatenate([out, np.stack(extra, axis=1)], axis=1)


#: named rewards: ``paper`` (the default, the paper's Appendix B) and ``navigation``, a
#: first candidate that prices time (docs/training.md, "Through the crowd"): progress pays
#: the same per metre either way (a detour earns nothing back), every step costs 0.04 (the
#: least of those tried under which crossing like the ORCA robot returns more than the
#: detour, discounted), and a proxemic zone costs once when entered instead of on every step
#: inside
REWARD_PRESETS: dict[str, dict[str, float]] = {
    "paper": {},
    "navigation": {"retreat": 0.1, "time": 0.04, "proxemic": 0.0, "proxemic_entry": 0.25},
}


def reward_preset(name: str) -> RewardConfig:
    """The :class:`RewardConfig` of preset ``name`` (:data:`REWARD_PRESETS`)."""
    if name not in REWARD_PRESETS:
        raise ValueError(f"unknown reward preset {name!r}; valid choices: "
                         f"{', '.join(REWARD_PRESETS)}")
    return RewardConfig(**REWARD_PRESETS[name])
