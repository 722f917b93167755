"""Slow checks of the issue's learning targets, outside the default run (``pytest -m slow``):
the demo trains an SD policy that learned (>= 80 % goal on circle crossing under ``mixed``
within 10 minutes on 2 cores), and every Spiking-PPO-SD seed of the grid crosses an empty
room from any heading (>= 99 % goal)."""

import time
from pathlib import Path

import pytest

from sinrl.eval.evaluate import evaluate
from sinrl.eval.suite import get_suite
from sinrl.pipelines import demo
from sinrl.sim import SimConfig
from sinrl.train import load_policy

#: every Spiking-PPO-SD seed of the grid kept under docs/grid (tools/keep_run.sh)
GRID = sorted((Path(__file__).resolve().parents[1] / "docs" / "grid" / "spiking-ppo-sd"
               / "circle_crossing").glob("seed_*"))


@pytest.mark.slow
def test_the_demo_trains_a_policy_that_learned(tmp_path):
    start = time.monotonic()
    result = demo(tmp_path / "demo", SimConfig(scenario="circle_crossing"), progress=False)
    minutes = (time.monotonic() - start) / 60
    assert result["metrics"]["goal_rate"] >= 80.0
    assert minutes <= 10.0, f"the demo took {minutes:.1f} min"


@pytest.mark.slow
@pytest.mark.parametrize("run", GRID, ids=lambda p: p.name)
@pytest.mark.parametrize("condition", [c for c in get_suite("generalization")
                                       if c.name.startswith("empty")], ids=lambda c: c.name)
def test_every_sd_seed_crosses_an_empty_room(run, condition):
    metrics, _ = evaluate(load_policy(run), condition.sim(SimConfig()), 200, 0)
    assert metrics["goal_rate"] >= 99.0


@pytest.mark.slow
def test_the_navigation_reward_crosses_instead_of_going_around(tmp_path):
    """A Spiking-PPO-SD trained with the navigation reward on a small budget (1.5M PPO steps,
    ~15 min on 2 cores) takes a shorter path than the paper-reward SD of docs/results on the
    same 100 circle-crossing episodes (docs/training.md, "Through the crowd")."""
    from sinrl.train import resolve_config, train_run

    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 1_500_000, None, "orca",
                            {"reward": {"preset": "navigation"}})
    run = train_run(config, tmp_path / "nav", progress=False)
    sim = SimConfig(scenario="circle_crossing")
    ours, _ = evaluate(load_policy(run), sim, 100, 0)
    paper, _ = evaluate(load_policy(Path(__file__).resolve().parents[1] / "docs" / "results"
                                    / "spiking-ppo-sd"), sim, 100, 0)
    assert ours["goal_rate"] >= 50.0
    assert ours["dr_success_mean"] < paper["dr_success_mean"] - 0.3
