"""Human motion models as registry entries (docs/extending.md, "Add a human motion model")."""

import numpy as np
import pytest

from sinrl.policies import ROBOT_MODELS
from sinrl.sim import CrowdSim, SimConfig
from sinrl.sim.motion import MOTION_MODELS, MotionModel, get_model, register


def test_a_registered_model_drives_the_humans():
    def stand_still(state, config, pref, first, last, out):
        out[:, first:last] = 0.0

    register(MotionModel("frozen_test", "humans who stand still", stand_still, plans=False))
    try:
        sim = CrowdSim(SimConfig(scenario="circle_crossing", human_model="frozen_test"), 2)
        sim.seed([0, 1])
        sim.reset()
        start = sim.state.pos[:, 1:].copy()
        for _ in range(5):
            sim.step(np.zeros((2, 2)))
        np.testing.assert_array_equal(sim.state.pos[:, 1:], start)
    finally:
        MOTION_MODELS.pop("frozen_test")
    with pytest.raises(ValueError, match="unknown human model 'frozen_test'"):
        get_model("frozen_test")


def test_robots_plan_only_with_the_models_whose_entry_allows_it():
    assert set(ROBOT_MODELS) == {n for n, m in MOTION_MODELS.items() if m.plans}
    assert "orca" in ROBOT_MODELS and "replay" not in ROBOT_MODELS
