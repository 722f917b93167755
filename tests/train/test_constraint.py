"""A reward term as a constraint: the weight's step, bad settings, a run that moves the
weight, writes it down and resumes where it was."""

import csv
import json
import math

import pytest

from sinrl.train import resolve_config, train_run
from sinrl.train.constraint import ConstraintConfig, weight_at

SMALL = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
         "imitation": {"episodes": 0}}


def test_the_weight_grows_above_the_budget_shrinks_below_and_stays_in_bounds():
    c = ConstraintConfig("collision", budget=0.05, lr=0.1, low=1.0, high=8.0)
    assert c.step(4.0, 0.05) == 4.0
    assert c.step(4.0, 0.10) == pytest.approx(4.0 * math.exp(0.1))
    assert c.step(4.0, 0.0) == pytest.approx(4.0 * math.exp(-0.1))
    assert c.step(4.0, 0.5) == pytest.approx(4.0 * math.exp(0.2))  # the error clipped at 2
    assert c.step(7.9, 10.0) == 8.0 and c.step(1.01, 0.0) == 1.0


@pytest.mark.parametrize(("data", "message"), [
    ({"term": "goal"}, "unknown constraint.term 'goal'"),
    ({"term": "collision", "budget": 0.0}, "constraint.budget"),
    ({"term": "collision", "low": 4.0, "high": 2.0}, "constraint.low"),
    ({"terms": "collision"}, "unknown constraint setting"),
])
def test_bad_constraints_are_refused(data, message):
    with pytest.raises(ValueError, match=message):
        ConstraintConfig.from_dict(data)


def _rows(run):
    with (run / "constraint.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_a_constrained_run_moves_the_weight_and_resumes_with_it(tmp_path):
    overrides = {**SMALL, "constraint": {"term": "collision", "budget": 0.01, "lr": 0.5,
                                         "high": 1000.0}}
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 512, None, "orca",
                            overrides)
    run = train_run(config, tmp_path / "run", progress=False, checkpoint_every=256)
    rows = _rows(run)
    assert rows[0]["timesteps"] == "0" and float(rows[0]["weight"]) == 4.0
    # one row per rollout that finished episodes (a rollout without one keeps the weight)
    steps = [int(r["timesteps"]) for r in rows[1:]]
    assert len(steps) >= 2 and steps == sorted(set(steps)) and all(s % 128 == 0 for s in steps)
    # a fresh policy collides far more than 1 %: the penalty grew after every rollout
    weights = [float(r["weight"]) for r in rows]
    assert all(b > a for a, b in zip(weights, weights[1:], strict=False))
    assert weight_at(run, steps[0]) == weights[1] and weight_at(run, 10) == 4.0
    longer = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 640, None, "orca",
                            overrides)
    train_run(longer, run, resume=True, progress=False)
    after = _rows(run)[len(rows):]
    assert after and all(int(r["timesteps"]) > 512 for r in after)
    assert float(after[0]["weight"]) > weights[-1]  # it continued from the last weight
    assert json.loads((run / "config.json").read_text())["constraint"]["term"] == "collision"


def test_with_a_training_mix_only_the_run_s_own_scene_pays_into_the_cost():
    from types import SimpleNamespace

    from sinrl.envs import ObservationConfig, RewardConfig
    from sinrl.envs.mixture import MixConfig, MixPart, make_training_env
    from sinrl.sim import SimConfig
    from sinrl.train.constraint import ConstraintCallback

    env = make_training_env(SimConfig(), 4, 0, ObservationConfig(), RewardConfig(),
                            MixConfig((MixPart(0.5, {"scenario": "room"}),)))
    callback = ConstraintCallback(ConstraintConfig("collision"), 4.0, None)
    callback.model = SimpleNamespace(get_env=lambda: env)
    hit = {"episode_metrics": {"outcome": "collision", "proxemic_violations": 0}}
    goal = {"episode_metrics": {"outcome": "goal", "proxemic_violations": 0}}
    callback.locals = {"infos": [goal, hit, hit, hit]}  # envs 2, 3 are the room's
    callback._on_step()
    assert callback.costs == [0.0, 1.0]
    callback._apply()
    assert all(part.core.reward_config.collision == 4.0 for part in env.parts)
