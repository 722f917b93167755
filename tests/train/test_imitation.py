"""Imitation of the ORCA teacher: demonstrations, the supervised fit, the run's files."""

import numpy as np
import pytest
import torch

from sinrl.envs import make_vec_env
from sinrl.policies import ModelBasedPolicy
from sinrl.train import checkpoints, resolve_config
from sinrl.train.imitation import ImitationConfig, fit_policy, teacher_rollouts
from sinrl.train.runner import build_model


def test_rollouts_pair_observations_with_teacher_actions_and_returns():
    env = make_vec_env("circle_crossing", 3, seed=5)
    teacher = ModelBasedPolicy("orca", responsibility=1.0)
    obs, actions, returns = teacher_rollouts(env, teacher, 4, 0.9, lambda _e, o: o)
    assert obs.shape == (len(actions), env.observation_space.shape[0])
    assert actions.shape == (len(obs), 2) and returns.shape == (len(obs),)
    again = teacher_rollouts(make_vec_env("circle_crossing", 3, seed=5), teacher, 4, 0.9,
                             lambda _e, o: o)
    np.testing.assert_array_equal(again[1], actions)  # seeded: the same demonstrations
    assert np.all(np.abs(actions) <= 1.0)


def test_the_fit_brings_the_policy_to_the_teacher(tmp_path):
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 64, None, "orca",
                            {"ppo": {"n_envs": 2}, "imitation": {"episodes": 0}})
    model, _ = build_model(config, tmp_path)
    env = make_vec_env("circle_crossing", 4, seed=1)
    obs, actions, returns = teacher_rollouts(env, ModelBasedPolicy("orca"), 8, 0.99,
                                             lambda _e, o: o)
    history = fit_policy(model.policy, obs, actions, returns,
                         ImitationConfig(episodes=8, epochs=12, batch_size=64))
    assert history[-1]["action_mse"] < 0.6 * history[0]["action_mse"]
    assert history[-1]["value_mse"] < history[0]["value_mse"]
    with torch.no_grad():
        mean = model.policy.get_distribution(torch.as_tensor(obs)).distribution.mean.numpy()
    assert np.mean((mean - actions) ** 2) < np.mean((actions - actions.mean(0)) ** 2)


def test_runs_imitate_when_asked(tmp_path):
    small = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 2},
             "imitation": {"episodes": 3, "epochs": 2, "dagger_episodes": 2, "dagger_epochs": 1}}
    config = resolve_config("si-ppo", "random", 0, 64, None, "orca", small)
    assert config["imitation"]["episodes"] == 3 and config["imitation"]["teacher"] == "orca"
    build_model(config, tmp_path / "a")
    assert len((tmp_path / "a/imitation.csv").read_text().splitlines()) == 1 + 2
    config["imitation"]["episodes"] = 0
    build_model(config, tmp_path / "b")
    assert not (tmp_path / "b/imitation.csv").exists()
    with pytest.raises(ValueError, match="imitation teacher"):
        ImitationConfig(teacher="sarl")


def test_dagger_rollouts_are_driven_by_the_student_and_labelled_by_the_teacher():
    teacher = ModelBasedPolicy("orca", responsibility=1.0)
    env = make_vec_env("circle_crossing", 2, seed=3)
    stand_still = np.array([[-1.0, 0.0]], dtype=np.float32)
    obs, actions, _ = teacher_rollouts(env, teacher, 2, 0.99, lambda _e, o: o,
                                       driver=lambda o: np.repeat(stand_still, len(o), 0))
    # the student drove: standing still, both episodes run to the 200-step time limit
    # (the teacher would have reached its goals far sooner) ...
    assert len(obs) == 2 * 200
    # ... yet the labels are the teacher's, who would have driven
    assert actions[:, 0].max() > 0.0


def test_dagger_rounds_are_recorded(tmp_path):
    small = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 2},
             "imitation": {"episodes": 2, "epochs": 1, "dagger_rounds": 2,
                           "dagger_episodes": 2, "dagger_epochs": 1}}
    config = resolve_config("spiking-ppo-sd", "random", 0, 64, None, "orca", small)
    build_model(config, tmp_path / "a")
    lines = (tmp_path / "a/imitation.csv").read_text().splitlines()
    assert lines[0] == "round,epoch,action_mse,value_mse"
    assert [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2"]
    # the datasets and fit checkpoints go once the PPO checkpoint that follows is written
    assert not (tmp_path / "a/imitation").exists()
    assert checkpoints.checkpoints(tmp_path / "a/checkpoints")


def test_the_teacher_drives_every_part_of_a_training_mix():
    from sinrl.envs import ObservationConfig, RewardConfig
    from sinrl.envs.mixture import MixConfig, MixPart, make_training_env
    from sinrl.policies import ModelBasedPolicy
    from sinrl.sim import SimConfig
    from sinrl.train.imitation import mixed_rollouts

    mix = MixConfig((MixPart(0.25, {"scenario": "room"}),))
    env = make_training_env(SimConfig(), 4, 0, ObservationConfig(max_obstacles=2),
                            RewardConfig(), mix)
    seen = []

    def record(part, obs):
        seen.append(part.core.sim_config.scenario)
        return obs

    obs, actions, returns = mixed_rollouts(env, ModelBasedPolicy("orca"), 8, 0.99, record)
    assert {"circle_crossing", "room"} <= set(seen)  # 6 episodes in the open, 2 in the room
    assert len(obs) == len(actions) == len(returns)
    assert obs.shape[1] == env.observation_space.shape[0]
