"""Humans' awareness of the robot: presets, sampling, and its effect on ORCA and SFM."""

import math
from pathlib import Path

import numpy as np
import pytest

from sinrl.sim import AWARENESS_PRESETS, AwarenessMix, CrowdSim, SimConfig
from sinrl.sim.awareness import resolve_awareness
from sinrl.sim.config import with_overrides

DATA = Path(__file__).parent / "data"
#: the paper's scenarios, whose recorded traces lie in ``data/``
PAPER_SCENARIOS = ("circle_interaction", "circle_crossing", "random")


def replay(config, seeds, commands):
    """Positions after each command; finished envs reset as a VecEnv would."""
    sim = CrowdSim(config, len(seeds))
    sim.seed(seeds)
    sim.reset()
    trace = []
    for cmd in commands:
        events = sim.step(cmd)
        trace.append(sim.state.pos.copy())
        sim.reset(np.flatnonzero(events != 0))
    return np.stack(trace)


@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
@pytest.mark.parametrize("model", ["orca", "sfm"])
def test_courteous_is_the_simulator_before_awareness(scenario, model):
    rng = np.random.default_rng(5)
    commands = [np.stack([rng.uniform(0, 1, 3), rng.uniform(-0.8, 0.8, 3)], 1)
                for _ in range(40)]
    config = SimConfig(scenario=scenario, human_model=model, awareness="courteous")
    ours = replay(config, [11, 12, 13], commands)
    reference = np.load(DATA / "courteous_reference.npz")[f"{scenario}_{model}"]
    np.testing.assert_allclose(ours, reference, rtol=0, atol=1e-12)


@pytest.mark.parametrize("model", ["orca", "sfm"])
def test_humans_blind_to_the_robot_ignore_its_actions(model):
    config = SimConfig(scenario="circle_crossing", human_model=model, awareness="invisible")
    runs = []
    for v, turn in ((0.0, 0.0), (1.0, 0.6)):  # standing still vs driving in circles
        sim = CrowdSim(config, 4)
        sim.seed([0, 1, 2, 3])
        sim.reset()
        humans, alive = [], np.ones(4, bool)
        for _ in range(60):
            events = sim.step(np.tile([v, turn], (4, 1)))
            alive &= events == 0
            humans.append(np.where(alive[:, None, None], sim.state.pos[:, 1:], np.nan))
        runs.append(np.stack(humans))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.isfinite(runs[1][-1]).any()  # some env ran the whole time without a collision


@pytest.mark.parametrize("model", ["orca", "sfm"])
def test_the_gap_humans_leave_grows_with_their_awareness(model):
    # a straight-driving robot among humans that all share one awareness value; the gap is
    # the smallest body-edge distance of each episode (swept; negative on a collision)
    from sinrl.eval.evaluate import evaluate
    from sinrl.policies import GoalSeekingPolicy

    gaps, collisions = [], []
    for c in (0.0, 0.1, 0.25, 0.5, 1.0):
        config = SimConfig(scenario="circle_crossing", human_model=model,
                           awareness=AwarenessMix(0.0, c, c))
        metrics, _ = evaluate(GoalSeekingPolicy(), config, 64)
        gaps.append(metrics["min_distance_mean"])
        collisions.append(metrics["collision_rate"])
    assert all(b > a for a, b in zip(gaps, gaps[1:], strict=False)), gaps
    assert all(b <= a for a, b in zip(collisions, collisions[1:], strict=False)), collisions
    assert collisions[0] > 80 and gaps[0] < 0.0 < gaps[3]


def test_constant_presets_draw_no_random_numbers():
    for name in ("courteous", "invisible"):
        rng = np.random.default_rng(3)
        values = AWARENESS_PRESETS[name].sample(rng, 7)
        assert rng.random() == np.random.default_rng(3).random()
        assert np.all(values == (0.5 if name == "courteous" else 0.0))


def test_mixed_draws_blind_and_partly_yielding_humans():
    mix = AWARENESS_PRESETS["mixed"]
    values = mix.sample(np.random.default_rng(0), 20_000)
    assert np.mean(values == 0.0) == pytest.approx(mix.blind, abs=0.02)
    seen = values[values > 0]
    assert seen.min() >= mix.low and seen.max() <= mix.high
    assert np.std(seen) > 0.1  # a spread of shares, not one value


def test_layouts_carry_the_awareness_of_each_human():
    sim = CrowdSim(SimConfig(scenario="random", awareness="mixed"), 64)
    sim.seed(list(range(64)))
    sim.reset()
    humans = sim.state.awareness[:, 1:]
    assert np.all(sim.state.awareness[:, 0] == 0.5)
    assert 0.2 < np.mean(humans == 0.0) < 0.6 and np.all((humans >= 0) & (humans <= 0.5))


def test_bad_awareness_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown awareness preset 'shy'.*courteous, mixed"):
        SimConfig(awareness="shy")
    with pytest.raises(ValueError, match=r"awareness.blind must be a number in \[0, 1.0\]"):
        SimConfig(awareness={"blind": 1.5})
    with pytest.raises(ValueError, match="unknown awareness setting.*share.*valid: blind"):
        SimConfig(awareness={"blind": 0.2, "share": 0.3})
    with pytest.raises(ValueError, match="low <= high"):
        AwarenessMix(0.1, 0.4, 0.2)


@pytest.mark.parametrize("awareness", ["courteous", "invisible", "mixed",
                                       {"blind": 0.3, "low": 0.1, "high": 0.5}])
def test_awareness_round_trips_through_saved_configs(awareness):
    config = SimConfig(scenario="random", awareness=awareness)
    again = SimConfig.from_dict(config.to_dict())
    assert again == config
    assert again.awareness_mix == resolve_awareness(awareness)


def test_overrides_reach_every_setting_and_refuse_unknown_ones():
    config = with_overrides(SimConfig(), {"n_agents": 16, "human_model": "sfm",
                                          "orca.time_horizon": 3.0, "awareness": "invisible",
                                          "v_pref_range": [0.4, 0.9]})
    assert (config.agents, config.human_model, config.orca.time_horizon) == (16, "sfm", 3.0)
    assert config.awareness == "invisible" and config.v_pref_range == (0.4, 0.9)
    assert SimConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="unknown simulator setting 'agents'.*n_agents"):
        with_overrides(SimConfig(), {"agents": 3})
    with pytest.raises(ValueError, match="radius"):
        with_overrides(SimConfig(), {"radius": -1.0})
    assert math.isclose(SimConfig().circle_radius, 4.0)
