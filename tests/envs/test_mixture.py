"""The training mix: shares -> environments, each part replays its own env, bad mixes."""

import numpy as np
import pytest

from sinrl.envs import ObservationConfig, RewardConfig
from sinrl.envs.mixture import MixConfig, MixPart, MixtureVecEnv, make_training_env
from sinrl.envs.vec_env import CrowdNavVecEnv
from sinrl.sim import SimConfig

OBS = ObservationConfig(max_obstacles=2)
MIX = MixConfig((MixPart(0.25, {"scenario": "room"}),
                 MixPart(0.25, {"scenario": "zara2", "human_model": "replay"})))


def test_shares_become_environments_with_the_run_own_scene_first():
    configs = MIX.configs(SimConfig(), 8)
    assert [(c.scenario, c.human_model, n) for c, n in configs] == [
        ("circle_crossing", "orca", 4), ("room", "orca", 2), ("zara2", "replay", 2)]
    # a part naming another scenario takes that scenario's crowd, not the run's
    assert configs[1][0].agents == 10 and configs[0][0].agents == 8
    # an explicit crowd size of the part wins
    part = MixPart(0.5, {"scenario": "room", "n_agents": 4})
    assert MixConfig((part,)).configs(SimConfig(n_agents=6), 4)[1][0].agents == 4


def test_every_part_gets_an_environment_and_the_run_keeps_one():
    tiny = MixConfig((MixPart(0.01, {"scenario": "room"}),))
    assert [n for _, n in tiny.configs(SimConfig(), 16)] == [15, 1]
    with pytest.raises(ValueError, match="need more than ppo.n_envs = 2"):
        MIX.configs(SimConfig(), 2)


@pytest.mark.parametrize("data, message", [
    ({"parts": [{"share": 1.0, "sim": {"scenario": "room"}}]}, "share must be a number in"),
    ({"parts": [{"share": 0.6, "sim": {"scenario": "room"}},
                {"share": 0.4, "sim": {"scenario": "doorway"}}]}, "sum to 1"),
    ({"parts": [{"share": 0.5, "sim": {}}]}, "needs sim settings"),
    ({"parts": [{"share": 0.5}]}, "exactly the keys share and sim"),
    ({"parts": {"share": 0.5}}, "must be a list"),
    ({"scenes": []}, "unknown key"),
    ({"parts": [{"share": True, "sim": {"scenario": "room"}}]}, "share must be a number"),
])
def test_bad_mixes_are_refused_naming_the_problem(data, message):
    with pytest.raises(ValueError, match=message):
        MixConfig.from_dict(data)


def test_a_part_setting_the_simulator_does_not_know_is_refused():
    bad = MixConfig((MixPart(0.5, {"scenari": "room"}),))
    with pytest.raises(ValueError, match="unknown simulator setting 'scenari'"):
        bad.configs(SimConfig(), 4)


def test_round_trip():
    assert MixConfig.from_dict(MIX.to_dict()) == MIX
    assert MixConfig.from_dict({}).parts == ()


def _run(env, actions):
    obs = [env.reset()]
    rewards = []
    for action in actions:
        o, r, _, _ = env.step(action)
        obs.append(o)
        rewards.append(r)
    return np.stack(obs), np.stack(rewards)


def test_each_part_replays_its_own_env_seeded_at_its_offset():
    """Environment ``offset + e`` of the mixture seeded with ``s`` is environment ``e`` of the
    part's own env seeded with ``s + offset`` (SB3's seeding, part by part)."""
    mixture = make_training_env(SimConfig(), 8, 3, OBS, RewardConfig(), MIX)
    assert isinstance(mixture, MixtureVecEnv) and mixture.num_envs == 8
    actions = np.random.default_rng(0).uniform(-1, 1, (60, 8, 2))
    obs, rewards = _run(mixture, actions)
    for (config, count), lo in zip(MIX.configs(SimConfig(), 8), (0, 4, 6), strict=True):
        alone = CrowdNavVecEnv(config, count, OBS, RewardConfig())
        alone.seed(3 + lo)
        own_obs, own_rewards = _run(alone, actions[:, lo:lo + count])
        np.testing.assert_array_equal(obs[:, lo:lo + count], own_obs)
        np.testing.assert_array_equal(rewards[:, lo:lo + count], own_rewards)


def test_the_walled_part_sees_its_walls_and_the_open_part_none():
    mixture = make_training_env(SimConfig(), 8, 0, OBS, RewardConfig(), MIX)
    mixture.reset()
    own, room, _ = mixture.parts
    assert own.core.sim.state.obstacle_vertex.shape[1] == 0
    assert room.core.sim.state.obstacle_vertex.shape[1] > 0


def test_no_mix_is_the_plain_env():
    env = make_training_env(SimConfig(), 4, 0, OBS, RewardConfig(), MixConfig())
    assert type(env) is CrowdNavVecEnv


def test_parts_with_other_observations_are_refused():
    a = CrowdNavVecEnv(SimConfig(), 2, OBS)
    b = CrowdNavVecEnv(SimConfig(), 2, ObservationConfig(max_obstacles=0))
    with pytest.raises(ValueError, match="observation spaces differ"):
        MixtureVecEnv([a, b])


def test_a_wrong_number_of_actions_is_refused():
    env = make_training_env(SimConfig(), 8, 0, OBS, RewardConfig(), MIX)
    env.reset()
    with pytest.raises(ValueError, match=r"actions must have shape \(8, 2\)"):
        env.step(np.zeros((7, 2)))
