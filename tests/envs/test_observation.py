"""Observation layout, ordering, padding and history (docs/decisions.md, Observation)."""

import numpy as np
import pytest

from sinrl.envs import ObservationConfig, split_observation
from sinrl.envs.observation import (
    CLIP,
    build_observation,
    current_frames,
    fresh_history,
    push_frames,
)


def observe(state, cfg, history=None):
    frames = current_frames(state)
    hist = fresh_history(frames, cfg.history) if history is None else history
    return build_observation(state, hist, cfg)


def test_sizes():
    cfg = ObservationConfig(max_humans=9, history=2)
    assert cfg.human_features == 17
    assert cfg.size == 6 + 9 * 17 + 9


def test_robot_part_world_frame(state_factory):
    cfg = ObservationConfig(frame="world")
    s = state_factory((1.0, 1.0), [(3.0, 3.0)], goal=(2.0, 3.0), heading=0.7, v_pref=0.8)
    robot, _, _ = split_observation(observe(s, cfg), cfg)
    np.testing.assert_allclose(robot[0], [np.sqrt(5), 1.0, 2.0, 0.7, 0.8, 0.3], rtol=1e-6)


def test_robot_frame_rotates_every_vector_by_the_heading(state_factory):
    cfg = ObservationConfig(frame="robot", history=0)
    # heading +90 deg: world +y is the robot's forward (+x), world +x is its right (-y)
    s = state_factory((0.0, 0.0), [(1.0, 0.0)], goal=(0.0, 2.0), heading=np.pi / 2,
                      robot_vel=(0.0, 0.5), human_vel=[(0.0, 0.0)])
    robot, humans, _ = split_observation(observe(s, cfg), cfg)
    np.testing.assert_allclose(robot[0, :4], [2.0, 2.0, 0.0, np.pi / 2], atol=1e-6)
    # dp = p0 - p1 = (-1, 0) world -> (0, 1) robot ; dv = (0, 0.5) world -> (0.5, 0)
    np.testing.assert_allclose(humans[0, 0, 2:7], [1.0, 0.0, 1.0, 0.5, 0.0], atol=1e-6)


def test_humans_sorted_closest_first_and_padded(state_factory):
    cfg = ObservationConfig(max_humans=4, history=1)
    s = state_factory((0.0, 0.0), [(3.0, 0.0), (0.0, 1.0), (-2.0, 0.0)],
                      robot_vel=(0.5, 0.0), human_vel=[(0.0, 0.0), (0.0, 0.2), (0.1, 0.0)])
    s.radius[0, 2] = 0.25
    _, humans, mask = split_observation(observe(s, cfg), cfg)
    np.testing.assert_array_equal(mask[0], [1, 1, 1, 0])
    np.testing.assert_allclose(humans[0, :3, 2], [1.0, 2.0, 3.0])  # d, closest first
    # closest human (index 2): constant part, then [d, dp = p0 - pi, dv = v0 - vi]
    np.testing.assert_allclose(humans[0, 0, :7], [0.25, 0.55, 1.0, 0.0, -1.0, 0.5, -0.2],
                               rtol=1e-6)
    np.testing.assert_allclose(humans[0, 0, 7:12], humans[0, 0, 2:7])  # history = repeat
    np.testing.assert_array_equal(humans[0, 3], 0.0)


def test_history_keeps_each_humans_past_even_when_the_order_changes(state_factory):
    cfg = ObservationConfig(max_humans=2, history=1)
    s = state_factory((0.0, 0.0), [(1.0, 0.0), (0.0, 2.0)])
    hist = fresh_history(current_frames(s), cfg.history)
    s.pos[0, 1] = (3.0, 0.0)  # human 1 walks away: human 2 becomes the closest
    hist = push_frames(hist, current_frames(s))
    _, humans, _ = split_observation(build_observation(s, hist, cfg), cfg)
    np.testing.assert_allclose(humans[0, 0, [2, 7]], [2.0, 2.0])  # human 2 now and before
    np.testing.assert_allclose(humans[0, 1, [2, 7]], [3.0, 1.0])  # human 1 now and before


def test_fewer_slots_than_humans_keeps_the_closest(state_factory):
    cfg = ObservationConfig(max_humans=1, history=0)
    s = state_factory((0.0, 0.0), [(3.0, 0.0), (0.0, 1.0)])
    _, humans, mask = split_observation(observe(s, cfg), cfg)
    assert humans.shape == (1, 1, 7) and mask[0, 0] == 1
    assert humans[0, 0, 2] == pytest.approx(1.0)


def test_normalization_clips_into_the_sd_input_range(state_factory):
    s = state_factory((0.0, 0.0), [(30.0, 40.0)], goal=(60.0, 80.0), robot_vel=(9.0, 0.0))
    obs = observe(s, ObservationConfig())
    assert obs.dtype == np.float32
    assert obs.max() <= CLIP and obs.min() >= -4.0
    robot, humans, _ = split_observation(obs, ObservationConfig())
    # the goal keeps its direction when clipped
    np.testing.assert_allclose(robot[0, :3], [CLIP, 0.6 * CLIP, 0.8 * CLIP], rtol=1e-6)
    np.testing.assert_allclose(humans[0, 0, 2:5], [CLIP, -0.6 * CLIP, -0.8 * CLIP], rtol=1e-6)
    assert humans[0, 0, 5] == pytest.approx(CLIP)


def test_bad_config():
    with pytest.raises(ValueError, match="max_humans"):
        ObservationConfig(max_humans=0)


def test_the_route_target_points_the_goal_features_at_the_robot_s_waypoint():
    """On open floor the route is the goal: the same observation; in the doorway the goal
    features point at the waypoint of the robot's route (the door), not through the wall."""
    from sinrl.envs import CrowdNavCore
    from sinrl.sim import SimConfig

    for scenario, same in (("circle_crossing", True), ("doorway", False)):
        obs = {}
        for target in ("goal", "route"):
            core = CrowdNavCore(SimConfig(scenario=scenario), 4,
                                ObservationConfig(max_obstacles=2, target=target))
            core.reset(seeds=[0, 1, 2, 3])
            obs[target] = core.observe()
            state = core.sim.state
        assert np.array_equal(obs["goal"], obs["route"]) == same
        # the other features (humans, obstacles, mask) never change
        np.testing.assert_array_equal(obs["goal"][:, 3:], obs["route"][:, 3:])
        if not same:  # feature 0: the distance to the target, the first waypoint here
            waypoint = state.targets()[:, 0] - state.pos[:, 0]
            np.testing.assert_allclose(obs["route"][:, 0],
                                       np.minimum(np.linalg.norm(waypoint, axis=1), 4 - 1 / 32),
                                       atol=1e-5)


def test_a_registered_robot_feature_follows_the_six_and_every_consumer_takes_it():
    from sinrl.envs import CrowdNavCore
    from sinrl.envs.observation import ROBOT_FEATURE_ENTRIES, RobotFeature, register_feature
    from sinrl.sim import SimConfig

    def speed(state):  # the robot's speed and its share of v_pref
        v = np.linalg.norm(state.vel[:, 0], axis=-1)
        return np.stack([v, v / state.v_pref[:, 0]], axis=1)

    with pytest.raises(ValueError, match="unknown obs.extra robot feature 'speed'"):
        ObservationConfig(extra=("speed",))
    register_feature(RobotFeature("speed", "the robot's speed", 2, speed))
    try:
        plain, extended = ObservationConfig(), ObservationConfig(extra=["speed"])
        assert extended.extra == ("speed",) and extended.robot_features == 8
        assert extended.size == plain.size + 2
        cores = {}
        for name, config in (("plain", plain), ("extended", extended)):
            cores[name] = CrowdNavCore(SimConfig(), 2, config)
            cores[name].reset(seeds=[0, 1])
            cores[name].step(np.array([[1.0, 0.0], [0.0, 0.0]]))
        a, b = cores["plain"].observe(), cores["extended"].observe()
        np.testing.assert_array_equal(b[:, :6], a[:, :6])
        np.testing.assert_array_equal(b[:, 8:], a[:, 6:])  # humans and mask, shifted by 2
        np.testing.assert_allclose(b[:, 6:8], speed(cores["extended"].sim.state), rtol=1e-6)
        robot, agents, mask = split_observation(b, extended)
        assert robot.shape == (2, 8) and agents.shape[1] == extended.slots
    finally:
        ROBOT_FEATURE_ENTRIES.pop("speed", None)
