"""The models saved under ``docs/results/`` load and evaluate to the metrics recorded beside
them (``reference.json``, written when the model was copied there): a refactoring that
changes what a saved policy does, or how it is loaded, fails here."""

import json
from pathlib import Path

import pytest

from sinrl import load_policy
from sinrl.eval.evaluate import evaluate
from sinrl.sim import SimConfig

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
MODELS = sorted(p.parent for p in RESULTS.glob("*/reference.json"))
#: rates and counts must match exactly on any CPU
EXACT = {"goal_rate", "collision_rate", "timeout_rate", "pv"}
#: continuous metrics (the distance ratio, a mean of path lengths) of a float32 policy differ
#: in their last digits across CPUs: torch and MKL pick other SIMD kernels (AVX2, AVX-512)
#: whose float32 sums round differently, so an action moves by ~1e-7 relative and a path by
#: as much (measured: 2.191419089 on an AMD EPYC vs 2.191419087 here, 1e-9 relative). 1e-6
#: relative is a thousand times that, far below what any change of behaviour does (a
#: different action changes a distance ratio by ~1e-3).
CONTINUOUS_REL = 1e-6


def test_every_saved_model_has_a_reference():
    assert {p.name for p in MODELS} == {"sarl", "si-ppo", "spiking-ppo-cuba", "spiking-ppo-sd"}


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.name)
def test_a_saved_model_evaluates_as_recorded(model):
    reference = json.loads((model / "reference.json").read_text())
    policy = load_policy(model)
    assert policy.spec["sha256"] == reference["sha256"]
    assert policy.acts_on == policy.approach.acts_on  # the class and its entry agree
    for scenario, expected in reference["metrics"].items():
        sim = SimConfig(scenario=scenario, awareness=reference["awareness"])
        metrics, _ = evaluate(policy, sim, reference["episodes"], reference["seed"])
        exact = {k: v for k, v in expected.items() if k in EXACT}
        assert {k: metrics[k] for k in exact} == exact, scenario
        for key in set(expected) - EXACT:
            assert metrics[key] == pytest.approx(expected[key], rel=CONTINUOUS_REL), (scenario,
                                                                                      key)


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.name)
def test_a_saved_model_acts_between_walls_and_among_recorded_pedestrians(model):
    """Every saved model runs in the worlds made after it (blind to the walls: it was trained
    with ``obs.max_obstacles = 0``, so its observation there is today's open-floor one)."""
    policy = load_policy(model)
    for sim in (SimConfig(scenario="doorway"), SimConfig(scenario="zara1", human_model="replay")):
        metrics, episodes = evaluate(policy, sim, 2, 0, n_envs=2)
        assert metrics["episodes"] == 2
        assert metrics["goal_rate"] + metrics["collision_rate"] + metrics["timeout_rate"] == 100
        assert set(episodes.outcome) <= {"goal", "collision", "collision_obstacle", "timeout"}
