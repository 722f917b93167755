"""Run ``n`` episodes of any policy in the batched VecEnv and keep every trajectory.

With ``episode_seed`` (evaluation), episode ``k`` is drawn from a generator seeded with
``episode_seed(k)`` in whichever environment starts it, so episode ``k`` of a seed is the same
episode however many environments run the batch (``docs/decisions.md``, Seeding). Without,
episode ``k`` runs in environment ``k % E`` (the ``k // E``-th episode of that env's own
stream). Either way the episodes of a seed do not depend on the policy's speed.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from tqdm.auto import tqdm

from sinrl.envs.vec_env import CrowdNavVecEnv
from sinrl.files import replacing
from sinrl.sim import CrowdState, SimConfig
from sinrl.snn.blocks import frozen_weights


class Policy(Protocol):
    """An SB3-style policy, acting on observations ``(E, D)`` (any SB3 policy; ``acts_on``
    is ``"observation"`` where declared)."""

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]: ...


class StatePolicy(Protocol):
    """A policy that plans on the simulator state (ORCA, SFM, SARL's lookahead); it declares
    ``acts_on = "state"``."""

    acts_on: str

    def predict_state(self, state: CrowdState, sim_config: SimConfig,
                      deterministic: bool = True) -> np.ndarray: ...


def act(policy: Policy | StatePolicy, env: CrowdNavVecEnv, obs: np.ndarray,
        deterministic: bool = True) -> np.ndarray:
    """``(E, 2)`` actions of either kind of policy for the env's current step."""
    if getattr(policy, "acts_on", "observation") == "state":
        return policy.predict_state(env.core.sim.state, env.core.sim_config, deterministic)
    return policy.predict(obs, deterministic=deterministic)[0]


@dataclass
class Episodes:
    """Trajectories of ``K`` episodes, ``S`` = time limit in steps, ``n`` humans.

    Attributes:
        robot_pos, robot_vel: ``(K, S+1, 2)`` from the reset state on, NaN after the end.
        human_pos, human_vel: ``(K, S+1, n, 2)`` likewise.
        length: ``(K,)`` steps taken.  outcome: ``(K,)`` ``goal|collision|timeout`` or
            ``collision_obstacle``.
        goal: ``(K, 2)`` robot goal.  robot_radius, robot_v_pref: ``(K,)``.
        human_radius, proxemic_radius, human_goal: ``(K, n)``, ``(K, n)``, ``(K, n, 2)``.
        awareness: ``(K, n)`` each human's share of the avoidance toward the robot.
        metrics: the env's ``episode_metrics`` of each episode.
        obstacle_vertex, obstacle_next: ``(K, V, 2)``, ``(K, V)`` each episode's obstacles
            (:mod:`sinrl.sim.obstacles` records; ``V = 0``: open floor).
    """

    robot_pos: np.ndarray
    robot_vel: np.ndarray
    human_pos: np.ndarray
    human_vel: np.ndarray
    length: np.ndarray
    outcome: np.ndarray
    goal: np.ndarray
    robot_radius: np.ndarray
    robot_v_pref: np.ndarray
    human_radius: np.ndarray
    proxemic_radius: np.ndarray
    human_goal: np.ndarray
    awareness: np.ndarray
    metrics: list[dict[str, Any]]
    obstacle_vertex: np.ndarray | None = None
    obstacle_next: np.ndarray | None = None

    def __post_init__(self) -> None:
        k = len(self.length)
        if self.obstacle_vertex is None:
            self.obstacle_vertex = np.zeros((k, 0, 2))
        if self.obstacle_next is None:
            self.obstacle_next = np.zeros((k, 0), np.int64)

    def save(self, path: str | Path) -> None:
        """Write every array to an ``.npz`` file (metrics go to JSON elsewhere)."""
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "metrics"}
        with replacing(path) as tmp:
            with tmp.open("wb") as f:
                np.savez_compressed(f, **arrays)


def check_memory(nbytes: int, what: str) -> None:
    """A ``ValueError`` before allocating ``nbytes`` that this machine's free memory cannot
    hold (the trajectories of an evaluation are kept whole)."""
    try:
        free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):  # not a POSIX system: no check
        return
    if nbytes > free:
        raise ValueError(f"{what} need {nbytes / 2**30:,.1f} GiB for their trajectories; "
                         f"{free / 2**30:,.1f} GiB are free: evaluate fewer episodes")


def collect_episodes(env: CrowdNavVecEnv, policy: Policy | StatePolicy, n_episodes: int,
                     deterministic: bool = True, progress: bool = False,
                     episode_seed: Callable[[int], Any] | None = None) -> Episodes:
    """Run ``n_episodes`` episodes (env already seeded, not yet reset) and record them;
    ``episode_seed(k)`` seeds episode ``k`` (module docstring)."""
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    n_env = env.num_envs
    current = np.arange(n_env)  # episode index each env is running (>= n: idle)
    started = [0]  # episodes started so far (per-episode seeds)

    def seeds_for(envs: list[int]) -> list[Any]:
        out = []
        for e in envs:
            current[e] = started[0]
            out.append(episode_seed(started[0]))
            started[0] += 1
        return out

    if episode_seed is not None:
        env.episode_seeds = seeds_for
    try:
        return _run(env, policy, n_episodes, deterministic, progress, current,
                    step=n_env if episode_seed is None else 0)
    finally:
        env.episode_seeds = None


def _run(env: CrowdNavVecEnv, policy: Policy | StatePolicy, n_episodes: int,
         deterministic: bool, progress: bool, current: np.ndarray, step: int) -> Episodes:
    """The loop of :func:`collect_episodes`; ``current[e] += step`` when env ``e`` ends an
    episode (``step = 0``: the env's seeder has already set it)."""
    s = env.core.sim_config.time_limit
    n_hum = env.core.sim_config.agents - 1
    check_memory(32 * n_episodes * (s + 1) * (n_hum + 1),
                 f"{n_episodes:,} episodes of up to {s:,} steps with {n_hum} humans")
    rp = np.full((n_episodes, s + 1, 2), np.nan)
    rv, hp = rp.copy(), np.full((n_episodes, s + 1, n_hum, 2), np.nan)
    hv = hp.copy()
    length = np.zeros(n_episodes, np.int64)
    outcome = np.empty(n_episodes, dtype="<U18")
    state = env.core.sim.state
    walls = np.zeros((n_episodes, *state.obstacle_vertex.shape[1:]))
    wall_next = np.full((n_episodes, state.obstacle_next.shape[1]), -1, np.int64)
    goal, r_rad, r_vp = np.zeros((n_episodes, 2)), np.zeros(n_episodes), np.ones(n_episodes)
    h_rad, prox = np.zeros((n_episodes, n_hum)), np.zeros((n_episodes, n_hum))
    h_goal = np.zeros((n_episodes, n_hum, 2))
    aware = np.zeros((n_episodes, n_hum))
    metrics: list[dict[str, Any]] = [{} for _ in range(n_episodes)]
    obs = env.reset()
    infos = env.reset_infos

    def record(k: int, t: int, info: dict, e: int = -1) -> None:
        rp[k, t], rv[k, t] = info["robot"]["position"], info["robot"]["velocity"]
        hp[k, t], hv[k, t] = info["humans"]["position"], info["humans"]["velocity"]
        if t == 0:
            now = env.core.sim.state
            walls[k], wall_next[k] = now.obstacle_vertex[e], now.obstacle_next[e]
            goal[k], r_rad[k] = info["robot"]["goal"], info["robot"]["radius"]
            r_vp[k] = info["robot"]["v_pref"]
            h_rad[k], prox[k] = info["humans"]["radius"], info["humans"]["proxemic_radius"]
            h_goal[k], aware[k] = info["humans"]["goal"], info["humans"]["awareness"]

    for e in np.flatnonzero(current < n_episodes).tolist():
        record(int(current[e]), 0, infos[e], e)
    bar = tqdm(total=n_episodes, desc="episodes", disable=not progress)
    # torch policies keep their (quantized) weights fixed for the whole evaluation
    with frozen_weights(policy) if isinstance(policy, torch.nn.Module) else nullcontext():
        while np.any(current < n_episodes):  # noqa: B023 (the seeder updates it in place)
            action = act(policy, env, obs, deterministic)
            running = current.copy()  # a seeder moves ``current`` on inside the step
            obs, _, done, infos = env.step(np.asarray(action, dtype=np.float32))
            for e in np.flatnonzero(running < n_episodes).tolist():
                k, info = int(running[e]), infos[e]
                t = length[k] = length[k] + 1
                record(k, t, info)
                if done[e]:
                    outcome[k] = info["event"]
                    metrics[k] = info["episode_metrics"]
                    bar.update(1)
                    current[e] += step
                    if current[e] < n_episodes:
                        record(int(current[e]), 0, env.reset_infos[e], e)
    bar.close()
    return Episodes(rp, rv, hp, hv, length, outcome, goal, r_rad, r_vp, h_rad, prox, h_goal,
                    aware, metrics, walls, wall_next)
