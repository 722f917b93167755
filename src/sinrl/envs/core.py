"""``CrowdNavCore``: simulator + observation + reward for ``E`` environments.

The one place where a normalized action becomes a robot command, the reward is computed and
``info`` is assembled; both the batched :class:`~sinrl.envs.vec_env.CrowdNavVecEnv` and the
single :class:`~sinrl.envs.gym_env.CrowdNavEnv` are thin shells around it, so they step
identically.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sinrl.envs.action import PLANNER_FEATURE, ActionConfig
from sinrl.envs.observation import (
    ObservationConfig,
    build_observation,
    current_frames,
    fresh_history,
    push_frames,
)
from sinrl.envs.reward import RewardConfig, reward_terms, term_names
from sinrl.sim import EVENT_NAMES, CrowdSim, SimConfig


@dataclass
class StepResult:
    """Batched result of one step.

    Attributes:
        obs: ``(E, D)`` float32 observations after the step (before any reset).
        reward: ``(E,)`` float32 rewards.
        events: ``(E,)`` int8 event codes.
        terms: ``(E, T)`` reward terms (columns in :func:`~sinrl.envs.reward.term_names`
            order: the built-in :data:`~sinrl.envs.reward.TERMS`, then registered ones).
    """

    obs: np.ndarray
    reward: np.ndarray
    events: np.ndarray
    terms: np.ndarray

    def term(self, name: str) -> np.ndarray:
        """``(E,)`` values of the reward term ``name``."""
        return self.terms[:, term_names().index(name)]


def to_command(action: np.ndarray, v_pref: np.ndarray, max_dtheta: float) -> np.ndarray:
    """Map normalized actions ``(E, 2)`` in ``[-1, 1]`` to ``(v, dtheta)`` commands.

    ``v = v_pref (a0 + 1) / 2`` and ``dtheta = max_dtheta a1`` after clipping to ``[-1, 1]``.

    Raises:
        ValueError: on a wrong shape or a NaN/inf entry.
    """
    a = np.clip(check_action(action, v_pref.shape[0]), -1.0, 1.0)
    return np.stack([v_pref * (a[:, 0] + 1.0) / 2.0, max_dtheta * a[:, 1]], axis=1)


def check_action(action: np.ndarray, n_envs: int) -> np.ndarray:
    """``action`` as a float64 ``(n_envs, 2)`` array ((2,) for one env is accepted).

    Raises:
        ValueError: on a wrong shape or a NaN/inf entry.
    """
    action = np.asarray(action, dtype=np.float64)
    if action.ndim == 1:
        action = action[None]
    if action.shape != (n_envs, 2):
        raise ValueError(f"action must have shape ({n_envs}, 2) (or (2,) for one env), "
                         f"got {action.shape}")
    if not np.all(np.isfinite(action)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(action))[0])
        raise ValueError(f"action must be finite values in [-1, 1], got {action[bad]} at {bad}")
    return action


class CrowdNavCore:
    """Simulator, observation history and reward of ``n_envs`` environments; with a
    residual ``action_config`` the policy's action corrects a planner's
    (:mod:`sinrl.envs.action`)."""

    def __init__(self, sim_config: SimConfig, n_envs: int,
                 obs_config: ObservationConfig | None = None,
                 reward_config: RewardConfig | None = None,
                 action_config: ActionConfig | None = None) -> None:
        self.sim = CrowdSim(sim_config, n_envs)
        self.sim_config = sim_config
        self.obs_config = obs_config or ObservationConfig()
        self.reward_config = reward_config or RewardConfig()
        self.action_config = action_config or ActionConfig()
        if self.action_config.residual and PLANNER_FEATURE not in self.obs_config.extra:
            raise ValueError(f"action.base {self.action_config.base!r} needs the planner's "
                             f"action in the observation: add {PLANNER_FEATURE!r} to obs.extra")
        self._base: np.ndarray | None = None
        self.n_envs = self.sim.n_envs
        self.history = fresh_history(current_frames(self.sim.state), self.obs_config.history)

    def seed(self, seeds: Sequence[int | None]) -> None:
        self.sim.seed(seeds)

    def set_sim_config(self, config: SimConfig) -> None:
        """Use ``config`` from the next reset on (a curriculum); the crowd size must stay."""
        if config.agents != self.sim_config.agents:
            raise ValueError(f"set_sim_config cannot change the agents ({self.sim_config.agents}"
                             f" -> {config.agents}) of a running env")
        self.sim_config = self.sim.config = config

    def reset(self, envs: Sequence[int] | np.ndarray | None = None,
              seeds: Sequence[Any] | None = None) -> None:
        """New episodes in ``envs`` (all when ``None``), from fresh generators seeded with
        ``seeds`` when given (:meth:`CrowdSim.reset`); their frame history restarts."""
        envs = np.arange(self.n_envs) if envs is None else np.asarray(envs, dtype=np.int64)
        self.sim.reset(envs, seeds)
        if self._base is not None:  # the others' base stands: plan for the new episodes only
            self._base[envs] = self.action_config.base_actions(self.sim.state.subset(envs),
                                                               self.sim_config)
        frames = current_frames(self.sim.state)[envs]
        self.history[envs] = fresh_history(frames, self.obs_config.history)

    def observe(self) -> np.ndarray:
        """``(E, D)`` float32 observations of the current state."""
        planner = PLANNER_FEATURE in self.obs_config.extra
        given = {PLANNER_FEATURE: self.base_actions()} if planner else None
        return build_observation(self.sim.state, self.history, self.obs_config, given)

    def base_actions(self) -> np.ndarray:
        """``(E, 2)`` the planner's actions in the current state (the residual's base, else
        the ORCA robot's); computed once per state."""
        if self._base is None:
            self._base = self.action_config.base_actions(self.sim.state, self.sim_config)
        return self._base

    def step(self, action: np.ndarray) -> StepResult:
        """One step of every environment with normalized actions ``(E, 2)``; no reset."""
        state = self.sim.state
        if not self.action_config.direct:
            base = self.base_actions() if self.action_config.residual else None
            action = self.action_config.drive(base, check_action(action, state.n_envs), state,
                                              self.sim_config)
        command = to_command(action, state.v_pref[:, 0], self.sim_config.max_dtheta)
        prev_dist = state.goal_distance()
        events = self.sim.step(command)
        self._base = None
        self.history = push_frames(self.history, current_frames(self.sim.state))
        entries = self.sim.state.pv_count - state.pv_count
        terms = reward_terms(prev_dist, self.sim.state, events, self.reward_config, entries)
        reward = terms.sum(axis=1).astype(np.float32)
        return StepResult(self.observe(), reward, events, terms)

    def episode_metrics(self, env: int, event: int) -> dict[str, Any]:
        """End-of-episode metrics of environment ``env`` (docs/decisions.md, Evaluation).

        ``distance_ratio`` is the path length over the shortest path that ends the episode,
        ``start-goal distance - goal_tolerance`` (PD: a straight drive scores 1.0);
        ``min_distance`` is the smallest body-edge gap to any human (swept over each step);
        ``human_speed_deviation`` the mean ``| |v_i| - v_pref_i |`` of humans within
        ``interaction_radius`` that have not reached their goal.
        """
        s = self.sim.state
        n_dev = int(s.speed_dev_n[env])
        ideal = max(float(s.start_dist[env]) - self.sim_config.goal_tolerance, 1e-9)
        return {
            "outcome": EVENT_NAMES[event],
            "steps": int(s.steps[env]),
            "path_length": float(s.path_length[env]),
            "distance_ratio": float(s.path_length[env] / ideal),
            "proxemic_violations": int(s.pv_count[env]),
            "min_distance": float(s.min_gap[env]),
            "human_speed_deviation": float(s.speed_dev_sum[env] / n_dev) if n_dev else 0.0,
            "human_overlaps": int(s.human_overlaps[env]),
        }

    def infos(self, result: StepResult | None,
              envs: Sequence[int] | None = None) -> list[dict[str, Any]]:
        """Per-env ``info`` dicts of the current state (``result`` is ``None`` after a reset),
        for the environments ``envs`` (all when ``None``).

        Keys: ``event``, ``reward_terms`` (:func:`~sinrl.envs.reward.term_names`), ``robot``
        (``position``, ``velocity``, ``heading``, ``goal``, ``v_pref``, ``radius``) and ``humans``
        (``position`` (n, 2), ``velocity`` (n, 2), ``radius`` (n,), ``proxemic_radius`` (n,),
        ``goal`` (n, 2), ``awareness`` (n,): each human's hidden share of the avoidance toward
        the robot, :mod:`sinrl.sim.awareness`). The three nested entries are read-only
        :class:`RowView` mappings of this step's arrays, which the simulator never modifies
        afterwards (it replaces them).
        """
        s = self.sim.state
        n = self.n_envs
        names = term_names()
        terms = np.zeros((n, len(names))) if result is None else result.terms
        events = ["running"] * n if result is None else [EVENT_NAMES[c] for c in
                                                         result.events.tolist()]
        robot = {"position": s.pos[:, 0], "velocity": s.vel[:, 0], "heading": s.heading,
                 "goal": s.goal[:, 0], "v_pref": s.v_pref[:, 0], "radius": s.radius[:, 0]}
        humans = {"position": s.pos[:, 1:], "velocity": s.vel[:, 1:], "radius": s.radius[:, 1:],
                  "proxemic_radius": s.proxemic[:, 1:], "goal": s.goal[:, 1:],
                  "awareness": s.awareness[:, 1:]}
        columns = {name: terms[:, k] for k, name in enumerate(names)}
        for arr in (*robot.values(), *humans.values(), *columns.values()):
            arr.flags.writeable = False
        envs = range(n) if envs is None else envs
        return [{"event": events[e], "reward_terms": RowView(columns, e),
                 "robot": RowView(robot, e), "humans": RowView(humans, e)} for e in envs]


def plain_info(info: dict[str, Any]) -> dict[str, Any]:
    """``info`` with every :class:`RowView` turned into a plain ``dict``."""
    return {k: dict(v) if isinstance(v, RowView) else v for k, v in info.items()}


class RowView(Mapping):
    """Read-only mapping ``key -> columns[key][row]``: one environment's slice of batched
    arrays, built without copying (``dict(view)`` gives a plain dict)."""

    __slots__ = ("_columns", "_row")

    def __init__(self, columns: dict[str, np.ndarray], row: int) -> None:
        self._columns = columns
        self._row = row

    def __getitem__(self, key: str) -> Any:
        return self._columns[key][self._row]

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    def __repr__(self) -> str:
        return repr(dict(self))
