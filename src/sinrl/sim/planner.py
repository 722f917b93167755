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

import numpy as np

from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.config import SimConfig
from sinrl.sim.dynamics import model_velocities, wrap_angle
from sinrl.sim.motion import MOTION_MODELS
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
    speed = np.linalg.norm(velocity, axis=1)
    turn = wrap_angle(np.arctan2(velocity[:, 1], velocity[:, 0]) - heading)
    dtheta = np.where(speed > 1e-9, np.clip(turn, -max_dtheta, max_dtheta), 0.0)
    new = heading + dtheta
    v = np.clip(velocity[:, 0] * np.cos(new) + velocity[:, 1] * np.sin(new), 0.0, v_pref)
    return np.stack([2.0 * v / v_pref - 1.0, dtheta / max_dtheta], axis=1).astype(np.float32)


def observed_state(state: CrowdState, safety_space: float,
                   responsibility: float = RECIPROCAL) -> CrowdState:
    """The state as the robot may use it: humans' proxemic radii unknown (0), the robot's
    own margin ``safety_space`` in their place, every human assumed reciprocal (its hidden
    awareness replaced by 0.5), the robot taking ``responsibility`` of each avoidance."""
    seen = state.copy()
    seen.proxemic[:] = 0.0
    # the margin as a wider body: kept from humans (r_0 + s + r_j, as a proxemic radius s
    # would) and from walls alike
    seen.radius[:, 0] += safety_space
    seen.awareness[:] = RECIPROCAL
    seen.awareness[:, 0] = responsibility
    return seen


def planned_actions(state: CrowdState, config: SimConfig, model: str = "orca",
                    safety_space: float = 0.1, responsibility: float = RECIPROCAL
                    ) -> np.ndarray:
    """``(E, 2)`` normalized actions (``[-1, 1]``, the env's action space) of a robot that
    plans with ``model`` toward its goal at ``v_pref``."""
    seen = observed_state(state, safety_space, responsibility)
    vel = model_velocities(seen, config, model, first=0)
    return unicycle_action(vel[:, 0], state.heading, state.v_pref[:, 0], config.max_dtheta)
