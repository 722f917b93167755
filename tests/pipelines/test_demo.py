"""The demo's timing line: the phases it ran, the PPO phase from the curve, the rest imitation."""

import numpy as np

from sinrl.pipelines.demo import timing_line


def curve(ppo_seconds):
    return {"timesteps": np.array([2048, 4096]), "spent_s": np.array([1.0, ppo_seconds])}


def test_the_training_splits_into_imitation_and_ppo_and_installation_is_said():
    phases = {"shipped policy": 30.0, "training": 480.0, "evaluation": 6.0, "in all": 600.0}
    line = timing_line(phases, curve(360.0), installation=True)
    assert line.startswith("Demo: 10.0 min in all (from `make demo`'s start, installation "
                           "included) on ")
    assert "shipped policy 0.5 min, imitation 2.0 min, PPO 6.0 min, evaluation 0.1 min." in line


def test_a_demo_without_a_shipped_policy_does_not_list_one():
    phases = {"shipped policy": 0.0, "training": 60.0, "evaluation": 6.0, "in all": 66.0}
    line = timing_line(phases, curve(60.0), installation=False, ready=False)
    assert "shipped policy" not in line and "(the `sinrl demo` command)" in line
    assert "imitation 0.0 min, PPO 1.0 min" in line
