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
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numba import njit, prange

from sinrl.configs import check_range, check_types, from_mapping
from sinrl.sim.dynamics import COLLISION, GOAL, OBSTACLE, TIMEOUT
from sinrl.sim.state import CrowdState

TERMS = ("goal", "collision", "timeout", "progress", "retreat", "social_velocity",
         "social_proxemic")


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

    def __post_init__(self) -> None:
        check_types(self, "reward")
        for name, value in asdict(self).items():
            check_range(f"reward.{name}", value, 0.0)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RewardConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "reward")


@njit(cache=True, parallel=True)
def _terms(prev_goal_dist, pos, vel, goal, radius, proxemic, events, c, out):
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


def reward_terms(prev_goal_dist: np.ndarray, state: CrowdState, events: np.ndarray,
                 config: RewardConfig) -> np.ndarray:
    """Every term of the reward as ``(E, len(TERMS))`` float64; row sums are ``R_t``.

    Args:
        prev_goal_dist: ``(E,)`` robot-goal distance before the step.
        state: the state after the step (velocities are the step's).
        events: ``(E,)`` events of the step (:data:`sinrl.sim.EVENT_NAMES` indices).
    """
    c = np.array([config.goal, config.collision, config.timeout, config.progress,
                  config.retreat, config.velocity, config.proxemic, config.lam, config.r_si])
    out = np.empty((state.n_envs, len(TERMS)))
    _terms(prev_goal_dist, state.pos, state.vel, state.goal, state.radius, state.proxemic,
           events, c, out)
    return out
