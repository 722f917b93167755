"""Model-based robot policies: the robot plans with the simulator's human models.

:class:`ModelBasedPolicy` ``("orca" | "sfm")`` drives the robot with the planner of
:func:`sinrl.sim.planner.planned_actions` (what it observes, its ``safety_space`` and
``responsibility`` are described there; a residual policy's base calls the same planner).
These policies act on the simulator state, not on the observation vector:
``predict_state(state, sim_config)`` returns ``(E, 2)`` normalized actions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sinrl.configs import check_choice, check_range
from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.config import SimConfig
from sinrl.sim.planner import planned_actions, robot_models
from sinrl.sim.state import CrowdState

#: the motion models a robot may plan with (their entries' ``plans``)
ROBOT_MODELS = robot_models()

__all__ = ["ROBOT_MODELS", "ModelBasedPolicy"]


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
        return planned_actions(state, sim_config, self.model, self.safety_space,
                               self.responsibility)

    def __repr__(self) -> str:
        return (f"ModelBasedPolicy({self.model!r}, safety_space={self.safety_space}, "
                f"responsibility={self.responsibility})")
