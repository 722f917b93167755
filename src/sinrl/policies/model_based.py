"""Model-based robot policies: the robot plans with the simulator's human models.

:class:`ModelBasedPolicy` ``("orca" | "sfm")`` computes the velocity the motion model would
give the robot (agent 0) toward its goal at ``v_pref``, from what a robot can observe: the
humans' positions, velocities and body radii (not their goals or proxemic radii: the planner
treats every proxemic radius as 0 and keeps its own ``safety_space`` instead, PD 0.1 m; nor
how much each human yields to it: the planner assumes every human is reciprocal, 0.5).
:func:`unicycle_action` converts that holonomic velocity to the unicycle action space.

These policies act on the simulator state, not on the observation vector:
``predict_state(state, sim_config)`` returns ``(E, 2)`` normalized actions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sinrl.configs import check_choice, check_range
from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.config import SimConfig
from sinrl.sim.dynamics import model_velocities, wrap_angle
from sinrl.sim.motion import MOTION_MODELS
from sinrl.sim.state import CrowdState

#: the motion models a robot may plan with (their entries' ``plans``)
ROBOT_MODELS = tuple(name for name, model in MOTION_MODELS.items() if model.plans)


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


class ModelBasedPolicy:
    """The robot driven by ORCA or the social force model (no training).

    Args:
        model: ``orca`` or ``sfm``.
        safety_space: extra clearance in metres the robot keeps from humans' bodies.
        responsibility: the robot's share of each avoidance (0.5: reciprocal, as the humans'
            model; 1: it expects no human to avoid it).
    """

    #: what it acts on (declared; read by the rollout): observations or the simulator state
    acts_on = "state"

    def __init__(self, model: str = "orca", safety_space: float = 0.1,
                 responsibility: float = RECIPROCAL) -> None:
        check_choice("robot model", model, ROBOT_MODELS)
        check_range("safety_space", safety_space, 0.0)
        check_range("responsibility", responsibility, 0.0, 1.0, low_open=True)
        self.model = model
        self.safety_space = safety_space
        self.responsibility = responsibility
        self.spec: dict[str, Any] = {"algo": model, "obs_config": {},
                                     "safety_space": safety_space,
                                     "responsibility": responsibility}

    def predict_state(self, state: CrowdState, sim_config: SimConfig,
                      deterministic: bool = True) -> np.ndarray:
        """``(E, 2)`` normalized actions for the robots of ``state``."""
        seen = observed_state(state, self.safety_space, self.responsibility)
        vel = model_velocities(seen, sim_config, self.model, first=0)
        return unicycle_action(vel[:, 0], state.heading, state.v_pref[:, 0],
                               sim_config.max_dtheta)

    def __repr__(self) -> str:
        return (f"ModelBasedPolicy({self.model!r}, safety_space={self.safety_space}, "
                f"responsibility={self.responsibility})")
