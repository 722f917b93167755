"""The awareness curriculum: schedule, and the envs it sets during training."""

import pytest

from sinrl.sim import AWARENESS_PRESETS, AwarenessMix
from sinrl.sim.awareness import blend
from sinrl.train import resolve_config, train_run
from sinrl.train.curriculum import CurriculumConfig


def test_blend_moves_every_parameter_linearly():
    mix = blend(AWARENESS_PRESETS["courteous"], AwarenessMix(0.4, 0.0, 0.5), 0.25)
    assert (mix.blind, mix.low, mix.high) == (pytest.approx(0.1), pytest.approx(0.375), 0.5)
    assert blend(AwarenessMix(), AwarenessMix(1.0, 0.0, 0.0), 3.0) == AwarenessMix(1.0, 0, 0)


def test_schedule_reaches_the_target_at_its_fraction():
    target = AWARENESS_PRESETS["mixed"]
    course = CurriculumConfig("courteous", 0.5)
    assert course.mix_at(target, 0, 1000) == AWARENESS_PRESETS["courteous"]
    assert course.mix_at(target, 250, 1000).blind == pytest.approx(target.blind / 2)
    assert course.mix_at(target, 500, 1000) == target == course.mix_at(target, 900, 1000)
    assert CurriculumConfig().mix_at(target, 0, 1000) == target
    with pytest.raises(ValueError, match="curriculum.fraction"):
        CurriculumConfig(fraction=1.5)


def test_training_envs_follow_the_curriculum(tmp_path, monkeypatch):
    seen = []
    from sinrl.envs.core import CrowdNavCore

    original = CrowdNavCore.set_sim_config
    monkeypatch.setattr(CrowdNavCore, "set_sim_config",
                        lambda self, c: (seen.append(c.awareness_mix.blind), original(self, c)))
    small = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
             "imitation": {"episodes": 0}, "curriculum": {"start": "courteous", "fraction": 0.5}}
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 512, None, "orca", small)
    assert config["curriculum"] == {"start": "courteous", "fraction": 0.5}
    train_run(config, tmp_path / "run", progress=False)
    blind = AWARENESS_PRESETS["mixed"].blind
    assert seen[0] == 0.0 and seen[-1] == pytest.approx(blind) and len(seen) == 4
    assert seen == sorted(seen)
