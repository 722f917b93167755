"""Human motion models: one registry entry each (``orca``, ``sfm``; ``docs/extending.md``).

An entry's ``velocities(state, config, pref, first, out)`` writes the new velocities of
agents ``first..N-1`` of every environment into ``out`` ``(E, N, 2)`` from the current state
and the preferred velocities ``pref`` ``(E, N, 2)`` (toward each agent's goal at its
``v_pref``). The step (:mod:`sinrl.sim.dynamics`) and the model-based robots
(:mod:`sinrl.policies.model_based`, ``first=0``) call it; nothing else names a model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sinrl.sim.orca import orca_velocities
from sinrl.sim.sfm import sfm_velocities

if TYPE_CHECKING:
    from sinrl.sim.config import SimConfig
    from sinrl.sim.state import CrowdState

Velocities = Callable[["CrowdState", "SimConfig", np.ndarray, int, np.ndarray], None]


@dataclass(frozen=True)
class MotionModel:
    """One human motion model.

    Attributes:
        name: ``--human-model`` / ``sim.human_model``.
        summary: one line for the help texts and the docs.
        velocities: see the module docstring.
        plans: whether a robot may plan with it (the ORCA and SFM robots, ``first=0``).
    """

    name: str
    summary: str
    velocities: Velocities
    plans: bool = True


MOTION_MODELS: dict[str, MotionModel] = {}


def register(model: MotionModel, replace_entry: bool = False) -> MotionModel:
    """Add ``model`` to :data:`MOTION_MODELS` (``replace_entry`` one of the same name)."""
    if not isinstance(model, MotionModel):
        raise TypeError(f"register takes a MotionModel, got {type(model).__name__}")
    if model.name in MOTION_MODELS and not replace_entry:
        raise ValueError(f"motion model {model.name!r} is already registered")
    MOTION_MODELS[model.name] = model
    return model


def get_model(name: str) -> MotionModel:
    """The entry of ``name``; an unknown name is a ``ValueError`` listing them."""
    try:
        return MOTION_MODELS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown human model {name!r}; valid choices: "
                         f"{', '.join(MOTION_MODELS)}") from None


def _obstacles(state: CrowdState) -> tuple[np.ndarray, ...]:
    return (state.obstacle_vertex, state.obstacle_next, state.obstacle_prev,
            state.obstacle_convex, state.obstacle_direction)


def _orca(state: CrowdState, config: SimConfig, pref: np.ndarray, first: int,
          out: np.ndarray) -> None:
    o = config.orca
    orca_velocities(state.pos, state.vel, state.radius, state.proxemic, state.awareness, pref,
                    state.v_pref, first, o.neighbor_dist, o.max_neighbors, o.time_horizon,
                    config.dt, out, *_obstacles(state), o.time_horizon_obst)


def _sfm(state: CrowdState, config: SimConfig, pref: np.ndarray, first: int,
         out: np.ndarray) -> None:
    s = config.sfm
    sfm_velocities(state.pos, state.vel, state.radius, state.proxemic, state.awareness, pref,
                   state.v_pref, first, s.tau, s.strength, s.range, s.anisotropy,
                   s.neighbor_dist, config.dt, out, state.obstacle_vertex, state.obstacle_next,
                   state.obstacle_polygon, state.n_polygons, s.wall_strength, s.wall_range)


register(MotionModel("orca", "reciprocal velocity obstacles (RVO2's ORCA), walls as RVO2 "
                     "obstacles", _orca))
register(MotionModel("sfm", "social force model (Helbing & Molnar), walls repel", _sfm))
