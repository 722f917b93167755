"""``CrowdSim``: a batch of ``E`` crowd environments with per-environment generators.

Each environment ``e`` owns a ``numpy.random.Generator``; every random draw of that environment
(layouts, respawned goals) comes from it and from nothing else, so environment ``e`` of a batch
seeded with ``s`` replays exactly the episodes of a single environment seeded with ``s + e``
(Stable-Baselines3's seeding convention), whatever the batch size.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sinrl.sim import dynamics
from sinrl.sim.config import SimConfig
from sinrl.sim.scenarios import (
    get_scenario,
    obstacle_capacity,
    sample_layout,
    track_capacity,
)
from sinrl.sim.state import CrowdState


class CrowdSim:
    """``E`` environments of one scenario, stepped together.

    Args:
        config: the simulator configuration (scenario, agent count, human model, ...).
        n_envs: number of environments ``E >= 1``.
    """

    def __init__(self, config: SimConfig, n_envs: int) -> None:
        if not isinstance(n_envs, int | np.integer) or n_envs < 1:
            raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
        self.config = config
        self.n_envs = int(n_envs)
        self.state = CrowdState.zeros(self.n_envs, config.agents, *obstacle_capacity(config),
                                      track_capacity(config))
        self.rngs = [np.random.default_rng() for _ in range(self.n_envs)]

    def seed(self, seeds: Sequence[int | None]) -> None:
        """Give env ``e`` a fresh generator seeded with ``seeds[e]`` (``None``: OS entropy)."""
        if len(seeds) != self.n_envs:
            raise ValueError(f"need {self.n_envs} seeds, got {len(seeds)}")
        self.rngs = [np.random.default_rng(s) for s in seeds]

    def reset(self, envs: Sequence[int] | np.ndarray | None = None,
              seeds: Sequence[Any] | None = None) -> None:
        """Start a new episode in the given environments (all when ``None``); with ``seeds``
        (one per env, anything ``numpy.random.default_rng`` takes) each env's generator is
        replaced by a fresh one first, so that episode depends on its seed alone.

        The state arrays are replaced, never written in place, so views handed out earlier
        (``info`` entries) keep their values.
        """
        envs = np.arange(self.n_envs) if envs is None else np.asarray(envs, dtype=np.int64)
        if envs.size == 0:
            return
        if seeds is not None:
            if len(seeds) != envs.size:
                raise ValueError(f"need {envs.size} seeds, got {len(seeds)}")
            for e, s in zip(envs.tolist(), seeds, strict=True):
                self.rngs[e] = np.random.default_rng(s)
        layouts = [sample_layout(self.config, self.rngs[e]) for e in envs.tolist()]
        self.state = self.state.copy()
        self.state.place(envs, layouts, self.config.radius)

    def step(self, command: np.ndarray) -> np.ndarray:
        """Advance all environments by one step; returns ``(E,)`` events (int8).

        ``command`` is ``(E, 2)`` of ``(v, dtheta)`` in m/s and rad (see
        :func:`sinrl.sim.dynamics.step`). Environments that ended are not reset here.
        """
        self.state, events = dynamics.step(self.state, command, self.config)
        if self.config.respawn:
            self._respawn()
        return events

    def _respawn(self) -> None:
        """Send humans that reached their goal to a new goal of their scenario."""
        s = self.state
        d = np.linalg.norm(s.goal[:, 1:] - s.pos[:, 1:], axis=-1)
        resample = get_scenario(self.config.scenario).respawn == "resample"
        for e, i in zip(*np.nonzero(d <= self.config.goal_tolerance), strict=True):
            s.goal[e, i + 1] = sample_layout(self.config, self.rngs[e]).goal[0] if resample \
                else -s.pos[e, i + 1]
            if s.route.shape[2]:
                s.plan(e, np.array([i + 1]))
