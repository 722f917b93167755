"""Per-episode variation of the layouts (sinrl.sim.config.VariationConfig) and the robot alone."""

import math

import numpy as np
import pytest

from sinrl.envs import make_vec_env
from sinrl.sim import CrowdSim, SimConfig, sample_layout
from sinrl.sim.config import VariationConfig
from sinrl.sim.scenarios import PARK


def config(**variation):
    return SimConfig(scenario="circle_crossing", variation=VariationConfig(**variation))


def test_inactive_variation_draws_nothing():
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    plain = sample_layout(SimConfig(), a)
    off = sample_layout(config(share=0.0, crowd=(0.0, 0.5), standing=1.0), b)
    np.testing.assert_array_equal(plain.start, off.start)
    assert a.random() == b.random()  # the same numbers were drawn
    assert off.present.all()


def test_heading_turns_by_the_drawn_angle():
    rng = np.random.default_rng(0)
    for _ in range(50):
        lay = sample_layout(config(share=1.0, heading=(math.pi / 2, math.pi / 2)), rng)
        to_goal = lay.goal[0] - lay.start[0]
        turn = lay.heading - math.atan2(to_goal[1], to_goal[0])
        assert abs(abs(math.remainder(turn, 2 * math.pi)) - math.pi / 2) < 1e-9


def test_crowd_share_and_parking():
    rng = np.random.default_rng(1)
    counts = set()
    for _ in range(200):
        lay = sample_layout(config(share=1.0, crowd=(0.0, 1.0)), rng)
        assert lay.present[0]
        absent = ~lay.present
        counts.add(int(lay.present[1:].sum()))
        # absent humans stand at their goals, far beyond every neighbour distance
        assert np.all(np.linalg.norm(lay.start[absent], axis=1) >= PARK)
        np.testing.assert_array_equal(lay.start[absent], lay.goal[absent])
    assert counts == set(range(8))


def test_alone_empties_that_share_of_the_varied_episodes_and_zero_draws_nothing():
    rng = np.random.default_rng(4)
    empty = [not sample_layout(config(share=1.0, crowd=(1.0, 1.0), alone=0.3), rng
                               ).present[1:].any() for _ in range(1000)]
    assert 0.25 < np.mean(empty) < 0.35  # a full crowd otherwise: only `alone` empties it
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    one = sample_layout(config(share=1.0, crowd=(0.0, 1.0)), a)
    two = sample_layout(config(share=1.0, crowd=(0.0, 1.0), alone=0.0), b)
    np.testing.assert_array_equal(one.start, two.start)
    assert a.random() == b.random()


def test_standing_and_speeds():
    lay = sample_layout(config(share=1.0, standing=1.0, human_speed=(1.2, 1.3)),
                        np.random.default_rng(2))
    np.testing.assert_array_equal(lay.goal[1:], lay.start[1:])
    assert np.all((lay.v_pref[1:] >= 1.2) & (lay.v_pref[1:] <= 1.3))
    assert 0.5 <= lay.v_pref[0] <= 1.0  # the robot keeps its own range


def test_humans_standing_on_their_paths_keep_clear_of_the_robots_start_and_goal():
    rng = np.random.default_rng(6)
    sim = config(share=1.0, standing=1.0, standing_at="path")
    moved = 0
    for _ in range(200):
        lay = sample_layout(sim, rng)
        np.testing.assert_array_equal(lay.goal[1:], lay.start[1:])
        stands = lay.start[1:]
        for point in (lay.start[0], lay.goal[0]):
            assert np.linalg.norm(stands - point, axis=1).min() >= sim.min_spacing
        gaps = np.linalg.norm(stands[:, None] - stands[None], axis=-1)
        assert gaps[~np.eye(len(stands), dtype=bool)].min() >= sim.min_spacing - 1e-9
        # each stands on its own crossing path: inside the circle, not only on it
        moved += int((np.linalg.norm(stands, axis=1) < sim.circle_radius - 0.5).sum())
    assert moved > 0.5 * 200 * (sim.agents - 1)


def test_standing_on_paths_moves_only_the_standing_humans_that_take_part():
    """The same draws as standing at the start, then the standing humans present move onto
    their paths; the robot, the walking and the absent humans are where they were."""
    common = {"share": 1.0, "crowd": (0.0, 1.0), "standing": 0.5}
    for seed in range(30):
        at_start = sample_layout(config(**common), np.random.default_rng(seed))
        on_path = sample_layout(config(**common, standing_at="path"),
                                np.random.default_rng(seed))
        stands = np.all(at_start.goal == at_start.start, axis=1) & at_start.present
        stands[0] = False
        for name in ("v_pref", "awareness", "present"):
            np.testing.assert_array_equal(getattr(on_path, name), getattr(at_start, name))
        assert on_path.heading == at_start.heading
        np.testing.assert_array_equal(on_path.start[~stands], at_start.start[~stands])
        np.testing.assert_array_equal(on_path.goal[~stands], at_start.goal[~stands])
        np.testing.assert_array_equal(on_path.goal[stands], on_path.start[stands])


@pytest.mark.parametrize("bad", [{"share": 1.5}, {"crowd": (0.5, 0.2)}, {"crowd": (0.0, 2.0)},
                                 {"heading": (0.0, 4.0)}, {"human_speed": (0.0, 1.0)},
                                 {"standing": -0.1}, {"share": float("nan")}, {"alone": 1.5},
                                 {"standing_at": "goal"}])
def test_bad_variation_is_refused(bad):
    with pytest.raises(ValueError, match="variation"):
        SimConfig.from_dict({"variation": bad})


def test_absent_humans_are_not_observed_and_never_met():
    sim = config(share=1.0, crowd=(0.0, 0.0))
    env = make_vec_env("circle_crossing", 4, seed=0, sim_config=sim)
    obs = env.reset()
    assert np.all(obs[:, -9:] == 0)  # no slot is a human
    for _ in range(30):
        obs, reward, done, infos = env.step(np.tile([1.0, 0.0], (4, 1)))
        assert not any(i["event"] == "collision" for i in infos)
        assert np.all(obs[:, -9:] == 0)


def test_robot_alone_through_the_simulator():
    sim = CrowdSim(SimConfig(n_agents=1), 3)
    sim.seed([0, 1, 2])
    sim.reset()
    assert sim.state.pos.shape == (3, 1, 2)
    for _ in range(10):
        events = sim.step(np.tile([0.5, 0.0], (3, 1)))
    assert np.all(events != 2)


def test_training_runs_get_the_training_distribution_evaluations_do_not():
    from sinrl.cli import build_parser, sim_config, training_sim
    from sinrl.train.algorithms import NAVIGATION

    args = build_parser().parse_args(["train", "--algo", "spiking-ppo-sd", "--scenario",
                                      "circle_crossing", "--steps", "8", "--out", "x"])
    assert training_sim(args, "spiking-ppo-sd", {}).variation.share == NAVIGATION["share"]
    off = training_sim(args, "spiking-ppo-sd", {"sim": {"variation": {"share": 0.0}}})
    assert not off.variation.active
    ev = build_parser().parse_args(["eval", "--model", "orca", "--scenario",
                                    "circle_crossing", "--out", "x"])
    assert not sim_config(ev, "circle_crossing").variation.active
