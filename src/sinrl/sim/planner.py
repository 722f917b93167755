"""The robot's model-based planner: the action a motion model gives the robot (agent 0).

:func:`planned_actions` is what the ORCA and social-force robots do
(:class:`sinrl.policies.model_based.ModelBasedPolicy`) and what a residual policy corrects
(:class:`sinrl.envs.action.ActionConfig`, ``base``): both call it, so a residual of zero is
that robot exactly. The planner uses what a robot can observe: the humans' positions,
velocities and body radii (not their goals or proxemic radii: it treats every proxemic
radius as 0 and keeps its own ``safety_space`` instead, 0.1 m by default; nor how much each
human yields to it: it assumes every human is reciprocal, 0.5).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numba import njit

from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.config import SimConfig
from sinrl.sim.dynamics import model_velocities, wrap_angle
from sinrl.sim.motion import MOTION_MODELS
from sinrl.sim.orca import wall_velocities
from sinrl.sim.state import CrowdState


def robot_models() -> tuple[str, ...]:
    """The motion models a robot may plan with (their entries' ``plans``)."""
    return tuple(name for name, model in MOTION_MODELS.items() if model.plans)


def unicycle_action(velocity: np.ndarray, heading: np.ndarray, v_pref: np.ndarray,
                    max_dtheta: float) -> np.ndarray:
    """Normalized unicycle actions ``(E, 2)`` that best follow holonomic velocities.

    Turn toward ``velocity`` ``(E, 2)`` by at most ``max_dtheta``, then drive the projection
    of ``velocity`` on the new heading (never backwards, at most ``v_pref`` ``(E,)``).
    """
    out = np.empty((len(velocity), 2), np.float32)
    _unicycle_actions(np.asarray(velocity, np.float64), np.asarray(heading, np.float64),
                      np.asarray(v_pref, np.float64), float(max_dtheta), out)
    return out


@njit(cache=True)
def _unicycle_actions(velocity, heading, v_pref, max_dtheta, out):
    # one loop instead of a dozen numpy calls on (E,) arrays: the residual's base runs it
    # every step
    for e in range(len(velocity)):
        vx, vy = velocity[e, 0], velocity[e, 1]
        dtheta = 0.0
        if math.sqrt(vx * vx + vy * vy) > 1e-9:
            turn = wrap_angle(math.atan2(vy, vx) - heading[e])
            dtheta = min(max(turn, -max_dtheta), max_dtheta)
        new = heading[e] + dtheta
        v = min(max(vx * math.cos(new) + vy * math.sin(new), 0.0), v_pref[e])
        out[e, 0] = 2.0 * v / v_pref[e] - 1.0
        out[e, 1] = dtheta / max_dtheta


def robot_margin(radius: np.ndarray, safety_space: float) -> np.ndarray:
    """``(E, N)`` radii with the robot's (agent 0) ``safety_space`` wider: the margin as a
    wider body, kept from humans (``r_0 + s + r_j``, as a proxemic radius ``s`` would) and
    from walls alike."""
    wider = radius.copy()
    wider[:, 0] += safety_space
    return wider


def observed_state(state: CrowdState, safety_space: float,
                   responsibility: float = RECIPROCAL) -> CrowdState:
    """The state as the robot may use it: humans' proxemic radii unknown (0), the robot's
    own margin ``safety_space`` in their place, every human assumed reciprocal (its hidden
    awareness replaced by 0.5), the robot taking ``responsibility`` of each avoidance."""
    # the other arrays are shared with ``state``, not copied
    radius = robot_margin(state.radius, safety_space)
    awareness = np.full_like(state.awareness, RECIPROCAL)
    awareness[:, 0] = responsibility
    return replace(state, proxemic=np.zeros_like(state.proxemic), radius=radius,
                   awareness=awareness)


def off_walls(state: CrowdState, config: SimConfig, actions: np.ndarray,
              safety_space: float = 0.1) -> np.ndarray:
    """``(E, 2)`` normalized ``actions`` kept off the walls: where driving one would bring
    the robot's body (``safety_space`` wider) into an obstacle within ORCA's obstacle horizon
    (``orca.time_horizon_obst``), the action drives the nearest velocity that does not (the
    ORCA robot's own wall constraints, without the humans); the others are returned as
    they are. Unchanged without obstacles."""
    if state.obstacle_vertex.shape[1] == 0:
        return actions
    a = np.clip(np.asarray(actions, np.float64), -1.0, 1.0)
    v_pref = state.v_pref[:, 0]
    speed = v_pref * (a[:, 0] + 1.0) / 2.0
    turn = state.heading + config.max_dtheta * a[:, 1]
    wanted = np.stack([speed * np.cos(turn), speed * np.sin(turn)], axis=1)
    safe = np.empty_like(wanted)
    radius = robot_margin(state.radius, safety_space)  # the planner's margin, as its base's
    wall_velocities(state.pos, state.vel, radius, wanted, state.v_pref, state.obstacle_vertex,
                    state.obstacle_next, state.obstacle_prev, state.obstacle_convex,
                    state.obstacle_direction, config.orca.time_horizon_obst, safe)
    moved = np.linalg.norm(safe - wanted, axis=1) > 1e-9
    out = np.array(actions, np.float32, copy=True)
    if moved.any():
        out[moved] = unicycle_action(safe[moved], state.heading[moved], v_pref[moved],
                                     config.max_dtheta)
    return out


def planned_actions(state: CrowdState, config: SimConfig, model: str = "orca",
                    safety_space: float = 0.1, responsibility: float = RECIPROCAL
                    ) -> np.ndarray:
    """``(E, 2)`` normalized actions (``[-1, 1]``, the env's action space) of a robot that
    plans with ``model`` toward its goal at ``v_pref``."""
    seen = observed_state(state, safety_space, responsibility)
    vel = model_velocities(seen, config, model, first=0, last=1)  # the robot alone
    return unicycle_action(vel[:, 0], state.heading, state.v_pref[:, 0], config.max_dtheta)
