"""Reward terms on hand-built states (docs/decisions.md, Reward)."""

import numpy as np
import pytest

from sinrl.envs import TERMS, RewardConfig, reward_terms
from sinrl.sim import COLLISION, GOAL, RUNNING, TIMEOUT

CFG = RewardConfig()


def terms(state, prev_dist, event):
    out = reward_terms(np.array([prev_dist]), state, np.array([event], np.int8), CFG)
    assert out.shape == (1, len(TERMS))
    return dict(zip(TERMS, out[0], strict=True))


def far_state(factory, **kw):
    return factory((0.0, 0.0), [(8.0, 8.0)], goal=(5.0, 0.0), **kw)


def test_progress_rewarded(state_factory):
    t = terms(far_state(state_factory), 5.25, RUNNING)
    assert t["progress"] == pytest.approx(0.1 * 0.25)
    assert t["retreat"] == 0.0
    assert sum(t.values()) == pytest.approx(0.025)


def test_retreat_penalized_twice_as_much(state_factory):
    t = terms(far_state(state_factory), 4.75, RUNNING)
    assert t["retreat"] == pytest.approx(-0.2 * 0.25)
    assert t["progress"] == 0.0


@pytest.mark.parametrize(("event", "name", "value"), [
    (GOAL, "goal", 4.0), (COLLISION, "collision", -4.0), (TIMEOUT, "timeout", -4.0)])
def test_terminal_terms_replace_progress(state_factory, event, name, value):
    t = terms(far_state(state_factory), 6.0, event)
    assert t[name] == value
    assert t["progress"] == t["retreat"] == 0.0
    assert sum(t.values()) == pytest.approx(value)


def test_no_human_within_r_si_gives_zero_social_reward(state_factory):
    t = terms(far_state(state_factory, robot_vel=(1.0, 0.0)), 5.0, RUNNING)
    assert t["social_velocity"] == 0.0 and t["social_proxemic"] == 0.0


def test_velocity_term_averages_over_humans_within_r_si(state_factory):
    # two humans inside r_SI = 2 m, one outside; the robot moves at (1, 0)
    s = state_factory((0.0, 0.0), [(1.5, 0.0), (0.0, -1.9), (3.0, 0.0)], goal=(5.0, 0.0),
                      robot_vel=(1.0, 0.0),
                      human_vel=[(0.0, 0.0), (1.0, 1.0), (-1.0, 0.0)])
    t = terms(s, 5.0, RUNNING)
    # ||v_i - v_0||: 1.0 and 1.0 ; mean 1.0
    assert t["social_velocity"] == pytest.approx(-0.058 * 1.0)
    assert t["social_proxemic"] == 0.0


def test_proxemic_term_counts_violated_zones(state_factory):
    # gaps (edge to edge): 1.5 - 0.6 = 0.9 and 0.9 - 0.6 = 0.3 ; zones 0.5 -> second violated
    s = state_factory((0.0, 0.0), [(1.5, 0.0), (0.0, 0.9)], goal=(5.0, 0.0), proxemic=0.5)
    t = terms(s, 5.0, RUNNING)
    assert t["social_proxemic"] == pytest.approx(-1.1 * 1 / 2)


def test_social_terms_also_on_terminal_steps(state_factory):
    s = state_factory((0.0, 0.0), [(0.5, 0.0)], goal=(5.0, 0.0), proxemic=0.5)
    t = terms(s, 5.0, COLLISION)
    assert t["collision"] == -4.0
    assert t["social_proxemic"] == pytest.approx(-1.1)


def test_negative_constant_rejected():
    with pytest.raises(ValueError, match="reward.goal"):
        RewardConfig(goal=-1.0)


def test_the_paper_preset_is_the_default_and_its_new_terms_are_zero(state_factory):
    from sinrl.envs.reward import reward_preset

    assert reward_preset("paper") == RewardConfig()
    t = terms(state_factory((0.0, 0.0), [(0.5, 0.0)], goal=(5.0, 0.0)), 5.25, RUNNING)
    assert t["time"] == 0.0 and t["proxemic_entry"] == 0.0


def test_the_time_term_costs_every_step(state_factory):
    cfg = RewardConfig(time=0.01)
    for event in (RUNNING, GOAL, COLLISION, TIMEOUT):
        out = reward_terms(np.array([5.25]), far_state(state_factory), np.array([event], np.int8),
                           cfg)
        assert out[0, TERMS.index("time")] == pytest.approx(-0.01)


def test_a_proxemic_entry_costs_once(state_factory):
    cfg = RewardConfig(proxemic=0.0, proxemic_entry=0.25)
    state = state_factory((0.0, 0.0), [(0.8, 0.0), (0.0, 0.9)], goal=(5.0, 0.0))
    out = reward_terms(np.array([5.0]), state, np.array([RUNNING], np.int8), cfg,
                       entries=np.array([2]))
    t = dict(zip(TERMS, out[0], strict=True))
    assert t["proxemic_entry"] == pytest.approx(-0.5) and t["social_proxemic"] == 0.0
    assert sum(t.values()) == pytest.approx(out.sum())


def test_a_step_into_a_zone_costs_the_entry_in_the_env():
    # the env counts the entries of a step from the simulator's PV counter
    from sinrl.envs import make_vec_env
    from sinrl.envs.reward import reward_preset

    env = make_vec_env("circle_crossing", 8, seed=0, reward_config=reward_preset("navigation"))
    env.reset()
    entries, costs = 0, 0.0
    for _ in range(60):
        before = env.core.sim.state.pv_count.copy()
        result = env.core.step(np.tile([[1.0, 0.0]], (8, 1)).astype(np.float32))
        after = env.core.sim.state.pv_count
        entries += int((after - before).sum())
        costs += float(result.term("proxemic_entry").sum())
        np.testing.assert_allclose(result.terms.sum(axis=1), result.reward, rtol=1e-6)
        env.core.reset(np.flatnonzero(result.events != 0))
    assert entries > 0 and costs == pytest.approx(-0.25 * entries)


def test_navigation_preset_resolves_with_overrides():
    from sinrl.train import resolve_config

    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 1000, None, "orca",
                            {"reward": {"preset": "navigation", "time": 0.02}})
    assert config["reward"]["time"] == 0.02 and config["reward"]["retreat"] == 0.1  # over it
    assert config["reward"]["proxemic"] == 0.0 and "preset" not in config["reward"]
    with pytest.raises(ValueError, match="unknown reward preset"):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 1000, None, "orca",
                       {"reward": {"preset": "fastest"}})


def test_a_registered_term_is_a_column_after_the_built_in_ones_weighted_by_its_config(
        state_factory):
    from sinrl.envs import CrowdNavCore
    from sinrl.envs.reward import EXTRA_TERMS, RewardTerm, register_term, term_names
    from sinrl.sim import SimConfig

    def standing(prev_goal_dist, state, events, entries):  # -1 while the robot stands
        return -(np.linalg.norm(state.vel[:, 0], axis=-1) < 0.1).astype(float)

    with pytest.raises(ValueError, match="unknown reward.extra term 'standing'"):
        RewardConfig(extra={"standing": 1.0})
    register_term(RewardTerm("standing", "a cost for standing still", standing))
    try:
        assert term_names() == (*TERMS, "standing")
        state = far_state(state_factory)  # the robot does not move
        config = RewardConfig(extra={"standing": 0.5})
        out = reward_terms(np.array([5.0]), state, np.array([RUNNING], np.int8), config)
        assert out.shape == (1, len(TERMS) + 1) and out[0, -1] == -0.5
        plain = reward_terms(np.array([5.0]), state, np.array([RUNNING], np.int8), CFG)
        assert plain[0, -1] == 0.0 and np.array_equal(plain[0, :-1], out[0, :-1])
        core = CrowdNavCore(SimConfig(), 2, reward_config=config)
        core.reset(seeds=[0, 1])
        step = core.step(np.array([[-1.0, 0.0], [1.0, 0.0]]))  # env 0 stands, env 1 drives
        np.testing.assert_allclose(step.terms.sum(axis=1), step.reward, atol=1e-6)
        assert step.term("standing").tolist() == [-0.5, 0.0]
        assert core.infos(step)[0]["reward_terms"]["standing"] == -0.5
        with pytest.raises(ValueError, match="is a built-in one"):
            register_term(RewardTerm("goal", "x", standing))
    finally:
        EXTRA_TERMS.pop("standing", None)
