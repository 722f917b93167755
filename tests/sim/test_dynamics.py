import math

import numpy as np
import pytest

from sinrl.sim import COLLISION, GOAL, RUNNING, TIMEOUT, SfmConfig, SimConfig, step
from sinrl.sim.dynamics import swept_distance, swept_distances, unicycle, wrap_angle

CFG = SimConfig(scenario="circle_crossing")


def test_unicycle_turns_then_drives():
    x, y, th, vx, vy = unicycle(1.0, 2.0, 0.0, 0.8, math.pi / 4, 0.25)
    assert th == pytest.approx(math.pi / 4)
    assert (vx, vy) == pytest.approx((0.8 * math.cos(math.pi / 4), 0.8 * math.sin(math.pi / 4)))
    assert (x, y) == pytest.approx((1.0 + 0.2 * math.cos(math.pi / 4),
                                    2.0 + 0.2 * math.sin(math.pi / 4)))


def test_unicycle_wraps_heading():
    _, _, th, _, _ = unicycle(0.0, 0.0, 3.0, 0.0, 0.5, 0.25)
    assert th == pytest.approx(3.5 - 2 * math.pi)
    assert -math.pi <= th < math.pi


def test_step_matches_unicycle_and_clips_command(state_factory):
    s = state_factory((0.0, 0.0), [(8.0, 8.0)], v_pref=0.6, heading=0.5)
    new, events = step(s, np.array([[5.0, 2.0]]), CFG)  # v -> 0.6, dtheta -> pi/4
    th = 0.5 + math.pi / 4
    np.testing.assert_allclose(new.pos[0, 0], [0.15 * math.cos(th), 0.15 * math.sin(th)])
    np.testing.assert_allclose(new.vel[0, 0], [0.6 * math.cos(th), 0.6 * math.sin(th)])
    assert new.heading[0] == pytest.approx(th)
    assert new.path_length[0] == pytest.approx(0.15)
    assert events[0] == RUNNING
    np.testing.assert_array_equal(s.pos[0, 0], [0.0, 0.0])  # input state untouched


def test_negative_speed_is_clipped_to_zero(state_factory):
    s = state_factory((0.0, 0.0), [(8.0, 8.0)])
    new, _ = step(s, np.array([[-1.0, 0.0]]), CFG)
    np.testing.assert_array_equal(new.pos[0, 0], [0.0, 0.0])


def test_swept_distance_analytic():
    # relative start (2, 1), relative velocity (-8, 0) over dt=0.5: passes x=0 at s=0.25
    assert swept_distance(2.0, 1.0, -8.0, 0.0, 0.5) == pytest.approx(1.0)
    # closest approach after the step: end of the segment counts
    assert swept_distance(2.0, 1.0, -1.0, 0.0, 0.5) == pytest.approx(math.hypot(1.5, 1.0))
    assert swept_distance(3.0, 4.0, 0.0, 0.0, 0.5) == pytest.approx(5.0)


def test_collision_is_swept_not_only_at_end(state_factory):
    # a fast human (no social force) crosses the standing robot within one step
    s = state_factory((0.0, 0.0), [(0.0, 1.0)], heading=math.pi / 2,
                      human_vel=(0.0, -8.0), human_goals=[(0.0, -10.0)])
    cfg = SimConfig(scenario="circle_crossing", human_model="sfm",
                    sfm=SfmConfig(strength=0.0, tau=1e9))
    s.v_pref[0, 1] = 8.0
    new, events = step(s, np.array([[0.0, 0.0]]), cfg)
    # after the step the human is at y = -1: no overlap at the end, but it crossed the robot
    assert new.pos[0, 1, 1] == pytest.approx(-1.0)
    assert np.linalg.norm(new.pos[0, 1] - new.pos[0, 0]) > 0.6
    assert events[0] == COLLISION


def test_goal_and_timeout_events(state_factory):
    s = state_factory((0.0, 0.0), [(8.0, 8.0)], goal=(0.4, 0.0))
    _, events = step(s, np.array([[1.0, 0.0]]), CFG)  # moves 0.25 -> 0.15 from goal
    assert events[0] == GOAL
    s = state_factory((0.0, 0.0), [(8.0, 8.0)])
    s.steps[0] = CFG.time_limit - 1
    _, events = step(s, np.array([[0.0, 0.0]]), CFG)
    assert events[0] == TIMEOUT


def test_collision_beats_goal(state_factory):
    s = state_factory((0.0, 0.0), [(0.5, 0.0)], goal=(0.2, 0.0))
    _, events = step(s, np.array([[0.0, 0.0]]), CFG)
    assert events[0] == COLLISION


def test_proxemic_entries_are_counted_once(state_factory):
    # the robot drives toward a static human with a 0.5 m zone: it enters once and stays
    s = state_factory((0.0, 0.0), [(2.0, 0.0)], proxemic=0.5, goal=(10.0, 5.0))
    cfg = SimConfig(scenario="circle_crossing", human_model="sfm", sfm=SfmConfig(strength=0.0))
    for _ in range(3):
        s, _ = step(s, np.array([[1.0, 0.0]]), cfg)  # 0.25 m per step: gap 1.4 -> 0.65
    assert s.pv_count[0] == 0
    s, _ = step(s, np.array([[1.0, 0.0]]), cfg)  # gap 0.4 < 0.5
    assert s.pv_count[0] == 1
    s, _ = step(s, np.array([[0.2, 0.0]]), cfg)
    assert s.pv_count[0] == 1
    assert s.min_gap[0] == pytest.approx(2.0 - 0.6 - 1.05, abs=1e-9)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_command_raises(state_factory, bad):
    s = state_factory((0.0, 0.0), [(8.0, 8.0)])
    with pytest.raises(ValueError, match="finite"):
        step(s, np.array([[bad, 0.0]]), CFG)


def test_wrong_command_shape_raises(state_factory):
    s = state_factory((0.0, 0.0), [(8.0, 8.0)])
    with pytest.raises(ValueError, match="shape"):
        step(s, np.zeros((2, 2)), CFG)


def test_swept_distances_is_the_scalar_check_for_every_pair():
    rng = np.random.default_rng(0)
    rel, vel = rng.normal(size=(3, 4, 2)), rng.normal(size=(3, 4, 2)) * 3
    got = swept_distances(rel, vel, 0.25)
    assert got.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert got[i, j] == swept_distance(*rel[i, j], *vel[i, j], 0.25)


def test_wrap_angle_on_floats_and_arrays():
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)
    np.testing.assert_allclose(wrap_angle(np.array([0.5, 2 * math.pi + 0.5, -4.0])),
                               [0.5, 0.5, 2 * math.pi - 4.0])
