"""Human motion models: one registry entry each (``orca``, ``sfm``; ``docs/extending.md``).

An entry's ``velocities(state, config, pref, first, last, out)`` writes the new velocities
of agents ``first..last-1`` of every environment into ``out`` ``(E, N, 2)`` from the current state
and the preferred velocities ``pref`` ``(E, N, 2)`` (toward each agent's goal at its
``v_pref``). The step (:mod:`sinrl.sim.dynamics`) and the model-based robots
(:mod:`sinrl.sim.planner`, the robot alone: ``first=0, last=1``) call it; nothing else
names a model. An entry's optional ``update(state, config)`` runs at the end of every step
on the new state (the replay models put pedestrians who enter or leave the recording in or
out of it).

* ``replay``: each human walks its recorded track (:mod:`sinrl.sim.recorded`): its velocity
  is the step to its next recorded position, it enters the scene where its pedestrian
  appears and leaves it (parked, out of every observation) where the pedestrian disappears;
  it never reacts to anyone (SocNavBench's protocol).
* ``replay_reactive``: as ``replay`` until the robot comes within ``react_distance`` of it;
  from then on it walks to where its recording would have taken it (its goal) with ORCA,
  yielding to the robot by its awareness, and stays in the scene.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sinrl.plugins import add_entry, declare, get_entry
from sinrl.sim.orca import orca_velocities
from sinrl.sim.scenarios import PARK, PARK_SPACING
from sinrl.sim.sfm import sfm_velocities

if TYPE_CHECKING:
    from sinrl.sim.config import SimConfig
    from sinrl.sim.state import CrowdState

Velocities = Callable[["CrowdState", "SimConfig", np.ndarray, int, int, np.ndarray], None]


@dataclass(frozen=True)
class MotionModel:
    """One human motion model.

    Attributes:
        name: ``--human-model`` / ``sim.human_model``.
        summary: one line for the help texts and the docs.
        velocities: see the module docstring.
        plans: whether a robot may plan with it (the ORCA and SFM robots, ``first=0, last=1``).
    """

    name: str
    summary: str
    velocities: Velocities
    plans: bool = True
    update: Callable[[CrowdState, SimConfig], None] | None = None


MOTION_MODELS: dict[str, MotionModel] = {}


def register(model: MotionModel, replace_entry: bool = False) -> MotionModel:
    """Add ``model`` to :data:`MOTION_MODELS` (``replace_entry`` one of the same name)."""
    return add_entry(MOTION_MODELS, model, MotionModel, "motion model", replace_entry)


def get_model(name: str) -> MotionModel:
    """The entry of ``name``; an unknown name is a ``ValueError`` listing them."""
    return get_entry(MOTION_MODELS, name, "human model")


def _obstacles(state: CrowdState) -> tuple[np.ndarray, ...]:
    return (state.obstacle_vertex, state.obstacle_next, state.obstacle_prev,
            state.obstacle_convex, state.obstacle_direction)


def _orca(state: CrowdState, config: SimConfig, pref: np.ndarray, first: int, last: int,
          out: np.ndarray) -> None:
    o = config.orca
    orca_velocities(state.pos, state.vel, state.radius, state.proxemic, state.awareness, pref,
                    state.v_pref, first, last, o.neighbor_dist, o.max_neighbors, o.time_horizon,
                    config.dt, out, *_obstacles(state), o.time_horizon_obst)


def _sfm(state: CrowdState, config: SimConfig, pref: np.ndarray, first: int, last: int,
         out: np.ndarray) -> None:
    s = config.sfm
    sfm_velocities(state.pos, state.vel, state.radius, state.proxemic, state.awareness, pref,
                   state.v_pref, first, last, s.tau, s.strength, s.range, s.anisotropy,
                   s.neighbor_dist, config.dt, out, state.obstacle_vertex, state.obstacle_next,
                   state.obstacle_polygon, state.n_polygons, s.wall_strength, s.wall_range)


def _replay(state: CrowdState, config: SimConfig, pref: np.ndarray, first: int, last: int,
            out: np.ndarray) -> None:
    _follow_tracks(state, config, max(first, 1), last, out)


def _follow_tracks(state: CrowdState, config: SimConfig, first: int, last: int,
                   out: np.ndarray) -> None:
    """Recorded humans (not reacting) step to their next recorded position, or stand."""
    if state.track.shape[2] == 0:
        raise ValueError(f"human model {config.human_model!r} needs a recorded scene "
                         f"(eth, hotel, univ, zara1, zara2), not {config.scenario!r}")
    t = np.minimum(state.steps + 1, state.track.shape[2] - 1)
    nxt = state.track[np.arange(state.n_envs), :, t]  # (E, N, 2)
    step = (nxt - state.pos) / config.dt
    follow = np.isfinite(nxt[..., 0]) & state.present & ~state.reacting
    follow[:, :first] = follow[:, last:] = False
    out[follow] = step[follow]
    still = ~follow & ~state.reacting
    still[:, :first] = still[:, last:] = False
    out[still] = 0.0


def _replay_reactive(state: CrowdState, config: SimConfig, pref: np.ndarray, first: int,
                     last: int, out: np.ndarray) -> None:
    if state.reacting.any():
        _orca(state, config, pref, max(first, 1), last, out)
    _follow_tracks(state, config, max(first, 1), last, out)


def _enter_and_leave(state: CrowdState, config: SimConfig) -> None:
    """After a step: humans whose pedestrian appears now enter at its position, those whose
    pedestrian is gone leave (parked); reacting humans stay."""
    t = np.minimum(state.steps, state.track.shape[2] - 1)
    now = state.track[np.arange(state.n_envs), :, t]
    seen = np.isfinite(now[..., 0])
    seen[:, 0] = True
    keep = state.reacting
    enter = seen & ~state.present & ~keep
    leave = ~seen & state.present & ~keep
    state.pos[enter] = now[enter]
    state.vel[enter] = 0.0
    e_idx, i_idx = np.nonzero(leave)
    state.pos[e_idx, i_idx, 0] = PARK + PARK_SPACING * i_idx
    state.pos[e_idx, i_idx, 1] = PARK
    state.vel[leave] = 0.0
    state.present[enter] = True
    state.present[leave] = False


def _react(state: CrowdState, config: SimConfig) -> None:
    """:func:`_enter_and_leave`, then humans the robot came within ``react_distance`` of
    start reacting."""
    _enter_and_leave(state, config)
    d = np.linalg.norm(state.pos - state.pos[:, :1], axis=-1)
    near = state.present & (d < config.react_distance)
    near[:, 0] = False
    state.reacting |= near


register(MotionModel("orca", "reciprocal velocity obstacles (RVO2's ORCA), walls as RVO2 "
                     "obstacles", _orca))
register(MotionModel("sfm", "social force model (Helbing & Molnar), walls repel", _sfm))
register(MotionModel("replay", "recorded pedestrians on their recorded paths, never "
                     "reacting", _replay, plans=False, update=_enter_and_leave))
register(MotionModel("replay_reactive", "recorded pedestrians who switch to ORCA once the "
                     "robot comes near", _replay_reactive, plans=False, update=_react))

#: the entry-point group of third-party motion models (a callable returning a
#: :class:`MotionModel`, or a module whose import calls :func:`register`)
PLUGIN_GROUP = "sinrl.motion_models"
declare(PLUGIN_GROUP, MotionModel, register)
