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
