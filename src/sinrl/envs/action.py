"""How a policy's action becomes the robot's command: directly (the paper's), or as a
residual on a model-based planner's action.

With ``base = "orca"`` the robot drives ``clip(b + scale * clip(a))`` where ``b`` is the
action the ORCA robot would take now (:func:`sinrl.sim.planner.planned_actions`) and ``a``
the policy's; the policy sees ``b`` as the robot feature ``planner_action``. A policy that
outputs zero is the ORCA robot exactly; training learns what to change, which is how a
learned local policy is put on top of a model-based one (residual policy learning,
docs/training.md, "Residual on the ORCA robot").
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from sinrl.configs import check_choice, check_range, check_types, from_mapping
from sinrl.envs.observation import RobotFeature, register_feature
from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.config import SimConfig
from sinrl.sim.planner import off_walls, planned_actions, robot_models
from sinrl.sim.state import CrowdState

#: the robot feature that carries the planner's action ``(E, 2)`` in the observation
PLANNER_FEATURE = "planner_action"
NO_BASE = "none"


@dataclass(frozen=True)
class ActionConfig:
    """The ``action`` section of a run: ``base`` ``none`` (the policy's action is the command,
    the paper's) or a planning motion model (``orca``, ``sfm``) whose action the policy's
    corrects, by ``scale`` times the policy's action; the planner keeps ``safety_space`` from
    the humans and takes ``responsibility`` of each avoidance (the ORCA robot's settings).
    ``walls``: keep the driven action off the walls (:func:`sinrl.sim.planner.off_walls`,
    with the same ``safety_space``): a shield between the policy and the robot."""

    base: str = NO_BASE
    scale: float = 1.0
    safety_space: float = 0.1
    responsibility: float = RECIPROCAL
    walls: bool = False

    def __post_init__(self) -> None:
        check_types(self, "action")
        check_choice("action.base", self.base, (NO_BASE, *robot_models()))
        check_range("action.scale", self.scale, 0.0, 2.0, low_open=True)
        check_range("action.safety_space", self.safety_space, 0.0)
        check_range("action.responsibility", self.responsibility, 0.0, 1.0, low_open=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> ActionConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data or {}, "action")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def direct(self) -> bool:
        """Whether the policy's action is the command as it is (the paper's)."""
        return not self.residual and not self.walls

    @property
    def residual(self) -> bool:
        """Whether the policy's action corrects a planner's."""
        return self.base != NO_BASE

    def base_actions(self, state: CrowdState, config: SimConfig) -> np.ndarray:
        """``(E, 2)`` the planner's normalized actions in ``state``: the residual's base, or
        without one the ORCA robot's (its default settings; the ``planner_action`` feature)."""
        if not self.residual:
            return planned_actions(state, config)
        return planned_actions(state, config, self.base, self.safety_space,
                               self.responsibility)

    def combine(self, base: np.ndarray, action: np.ndarray) -> np.ndarray:
        """``(E, 2)`` a residual's sum: ``clip(base + scale * clip(action))``."""
        return np.clip(base + self.scale * np.clip(action, -1.0, 1.0), -1.0, 1.0)

    def drive(self, base: np.ndarray | None, action: np.ndarray, state: CrowdState,
              config: SimConfig) -> np.ndarray:
        """``(E, 2)`` the actions the robot drives in ``state``: the residual's sum
        (:meth:`combine`; ``base`` the planner's actions, unused without one), kept off the
        walls where ``walls`` asks."""
        driven = self.combine(base, action) if self.residual else action
        return off_walls(state, config, driven, self.safety_space) if self.walls else driven


# the env fills the feature in with its own simulator settings and the residual's planner
# (:meth:`sinrl.envs.core.CrowdNavCore.observe`); the entry's value is for callers of
# build_observation without an env, under the default settings
register_feature(RobotFeature(
    PLANNER_FEATURE, "the ORCA robot's normalized action (v, turn) in this state; a residual "
    "policy's base (action.base) fills in its own planner's", 2,
    lambda state: planned_actions(state, SimConfig())))
