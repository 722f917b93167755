"""Residual actions: the policy's action corrects the ORCA robot's (sinrl.envs.action)."""

from dataclasses import replace

import numpy as np
import pytest

import sinrl
from sinrl.envs import ActionConfig, ObservationConfig, make_vec_env
from sinrl.envs.action import PLANNER_FEATURE
from sinrl.eval.rollout import collect_episodes
from sinrl.policies import ModelBasedPolicy
from sinrl.sim import SimConfig
from sinrl.sim.planner import planned_actions

RESIDUAL = ActionConfig(base="orca")
OBS = ObservationConfig(extra=(PLANNER_FEATURE,))


class Zero:
    """A policy that never corrects its base."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(obs), 2), np.float32), None


def episodes(policy, scenario, action_config=None, obs_config=None, n=12):
    env = make_vec_env(scenario, 4, seed=7, obs_config=obs_config,
                       action_config=action_config)
    return collect_episodes(env, policy, n, episode_seed=lambda k: 100 + k)


@pytest.mark.parametrize("scenario", ["circle_crossing", "doorway"])
def test_a_zero_residual_is_the_orca_robot(scenario):
    residual = episodes(Zero(), scenario, RESIDUAL, OBS)
    orca = episodes(ModelBasedPolicy("orca"), scenario)
    np.testing.assert_array_equal(residual.outcome, orca.outcome)
    np.testing.assert_allclose(residual.robot_pos, orca.robot_pos, atol=1e-5)


def test_the_observation_carries_the_planners_action():
    env = make_vec_env("circle_crossing", 5, seed=2, obs_config=OBS, action_config=RESIDUAL)
    obs, rng, resets = env.reset(), np.random.default_rng(0), 0
    for _ in range(40):  # through resets, which plan for the new episodes alone
        expected = planned_actions(env.core.sim.state, env.core.sim_config)
        np.testing.assert_allclose(obs[:, 6:8], expected, atol=1e-6)
        obs, _, dones, _ = env.step(rng.uniform(-1, 1, (5, 2)))
        resets += int(dones.sum())
    assert 0 < resets


def test_combine_adds_the_scaled_clipped_residual_and_clips():
    base = np.array([[0.5, 0.0], [0.9, -0.8], [-1.0, 0.2]])
    action = np.array([[0.2, 0.4], [0.5, 3.0], [-0.4, 0.0]])
    got = ActionConfig(base="orca", scale=0.5).combine(base, action)
    np.testing.assert_allclose(got, [[0.6, 0.2], [1.0, -0.3], [-1.0, 0.2]])
    # without a base or a shield the policy's action is the command as it is
    np.testing.assert_array_equal(ActionConfig().drive(None, action, None, None), action)


def test_a_residual_drives_the_planners_action_plus_its_own():
    residual = make_vec_env("circle_crossing", 3, seed=4, obs_config=OBS,
                            action_config=ActionConfig(base="orca", scale=0.5))
    plain = make_vec_env("circle_crossing", 3, seed=4)
    residual.reset(), plain.reset()
    rng = np.random.default_rng(1)
    for _ in range(6):
        act = rng.uniform(-1, 1, (3, 2))
        base = planned_actions(residual.core.sim.state, residual.core.sim_config)
        residual.step(act)
        plain.step(np.clip(base + 0.5 * act, -1, 1))
        np.testing.assert_allclose(residual.core.sim.state.pos, plain.core.sim.state.pos,
                                   atol=1e-9)


def test_a_residual_without_the_planner_feature_is_refused():
    with pytest.raises(ValueError, match="add 'planner_action' to obs.extra"):
        make_vec_env("circle_crossing", 2, action_config=RESIDUAL)
    with pytest.raises(ValueError, match="action.base"):
        ActionConfig(base="replay")
    with pytest.raises(ValueError, match="unknown action setting"):
        ActionConfig.from_dict({"bsae": "orca"})


def test_the_planner_feature_alone_is_the_orca_robots_action_under_the_envs_settings():
    # a slower turn than the default's: the feature must plan with the env's own settings
    config = replace(SimConfig(scenario="random"), max_dtheta=0.2)
    env = sinrl.make_vec_env("random", 3, seed=1, obs_config=OBS, sim_config=config)
    obs = env.reset()
    want = ModelBasedPolicy("orca").predict_state(env.core.sim.state, config)
    np.testing.assert_allclose(obs[:, 6:8], want, atol=1e-6)
    assert not np.allclose(want, ModelBasedPolicy("orca").predict_state(env.core.sim.state,
                                                                          SimConfig()))


def test_a_recorded_residual_drives_with_its_base():
    # the energy estimate records the observations a policy acts on: the recorder must
    # drive the robot as the residual does, not with the residual alone
    from sinrl.eval.energy import ObservationRecorder
    from sinrl.eval.evaluate import evaluate

    residual = Zero()
    residual.action_config = RESIDUAL
    _, own = evaluate(residual, "circle_crossing", 8, obs_config=OBS)
    _, recorded = evaluate(ObservationRecorder(residual), "circle_crossing", 8, obs_config=OBS)
    np.testing.assert_array_equal(recorded.outcome, own.outcome)
    np.testing.assert_array_equal(np.nan_to_num(recorded.robot_pos), np.nan_to_num(own.robot_pos))
    _, alone = evaluate(Zero(), "circle_crossing", 8, obs_config=OBS)  # no base: another robot
    assert not np.array_equal(np.nan_to_num(alone.robot_pos), np.nan_to_num(own.robot_pos))


def test_the_wall_shield_keeps_a_blind_robot_off_the_walls():
    from sinrl.eval.evaluate import evaluate
    from sinrl.train import load_policy

    outcomes = {}
    for walls in (False, True):
        seeker = load_policy("goal-seeker")
        seeker.action_config = ActionConfig(walls=walls)
        _, ep = evaluate(seeker, "doorway", 16)
        outcomes[walls] = ep.outcome
    assert np.sum(outcomes[False] == "collision_obstacle") >= 8  # it drives into the wall
    assert not np.any(outcomes[True] == "collision_obstacle")


def test_a_shielded_run_keeps_its_action_section():
    from sinrl.train import resolve_config

    config = resolve_config("spiking-ppo-sd", "doorway", 0, 100, None, "orca",
                            {"action": {"walls": True}, "imitation": {"episodes": 0}})
    assert config["action"]["walls"] and config["action"]["base"] == "none"
    assert "action" not in resolve_config("spiking-ppo-sd", "doorway", 0, 100, None, "orca", {})
