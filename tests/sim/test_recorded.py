"""Recorded crowds: the track files, the episode protocol and the replay models."""

import hashlib
import json
from importlib import resources

import numpy as np
import pytest

from sinrl.sim import CrowdSim, SimConfig
from sinrl.sim.recorded import (
    SCENES,
    START_CLEARANCE,
    Scene,
    Track,
    load_scene,
    read_sgan,
    read_tracks,
    window_tracks,
)


def test_the_packaged_files_are_the_converted_sources():
    data = resources.files("sinrl").joinpath("data/ethucy")
    meta = json.loads(data.joinpath("SOURCES.json").read_text())
    assert set(meta["scenes"]) == set(SCENES)
    assert meta["source"]["commit"] and meta["source"]["licence"]
    for name, digest in meta["outputs"].items():
        assert hashlib.sha256(data.joinpath(name).read_bytes()).hexdigest() == digest
    for scene in SCENES:
        assert load_scene(scene).slots == meta["slots"][scene]


def test_social_gan_text_converts_to_tracks(tmp_path):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
    from convert_ethucy import convert

    text = "0\t1.0\t0.0\t0.0\n10\t1.0\t0.4\t0.0\n20\t1.0\t0.8\t0.1\n10\t2.0\t5.0\t5.0\n" \
           "20\t2.0\t5.0\t4.6\n"
    (tmp_path / "scene.txt").write_text(text)
    rows = read_sgan(tmp_path / "scene.txt")
    assert rows.shape == (5, 4)
    with (tmp_path / "scene.npz").open("wb") as f:
        np.savez(f, **convert([rows]))
    tracks = read_tracks(tmp_path / "scene.npz")
    assert [(t.ped, len(t.time)) for t in tracks] == [(1, 3), (2, 2)]
    np.testing.assert_allclose(tracks[0].time, [0.0, 0.4, 0.8], atol=1e-6)
    np.testing.assert_allclose(tracks[1].xy, [[5.0, 5.0], [5.0, 4.6]], atol=1e-6)


def test_slots_never_hold_two_pedestrians_at_once():
    tracks = [Track(0, k, np.array([s, s + 2.0]), np.array([[0.0, k], [1.0, k]]))
              for k, s in enumerate([0.0, 1.0, 2.5, 3.0, 3.2])]
    scene = Scene("toy", tracks)
    assert scene.slots == 3  # at t = 3.2 the last three overlap
    out = window_tracks(scene, 0, 0.0, 24, 0.25, scene.slots)
    seen = np.isfinite(out[..., 0])
    grid = 0.25 * np.arange(25)
    inside = [np.sum((grid >= t.start - 1e-9) & (grid <= t.end + 1e-9)) for t in tracks]
    assert seen.sum() == sum(inside)  # every pedestrian kept, none overwritten
    for slot in out:  # one pedestrian after another: y tells them apart
        ys = slot[np.isfinite(slot[:, 0]), 1]
        assert np.all(np.diff(ys) >= 0)


@pytest.mark.parametrize("scene", SCENES)
def test_pedestrians_walk_their_recorded_tracks(scene):
    sim = CrowdSim(SimConfig(scenario=scene, human_model="replay"), 3)
    sim.seed([0, 1, 2])
    sim.reset()
    s = sim.state
    track = s.track
    first = track[:, 1:, 0]
    np.testing.assert_array_equal(s.present[:, 1:], np.isfinite(first[..., 0]))
    here = s.present[:, 1:]
    np.testing.assert_allclose(s.pos[:, 1:][here], first[here])
    d = np.linalg.norm(s.pos[:, 1:] - s.pos[:, :1], axis=-1)
    assert np.all(d[here] >= START_CLEARANCE)
    stand = np.zeros((3, 2))
    for t in range(1, 60):
        sim.step(stand)
        now = track[:, 1:, t]
        seen = np.isfinite(now[..., 0])
        np.testing.assert_array_equal(sim.state.present[:, 1:], seen)
        np.testing.assert_allclose(sim.state.pos[:, 1:][seen], now[seen], atol=1e-9)


def test_reactive_pedestrians_leave_their_track_near_the_robot():
    config = SimConfig(scenario="univ", human_model="replay_reactive", react_distance=3.0)
    sim = CrowdSim(config, 4)
    sim.seed([0, 1, 2, 3])
    sim.reset()
    track = sim.state.track
    for _ in range(40):
        sim.step(np.tile([[1.0, 0.0]], (4, 1)))
    s = sim.state
    assert s.reacting.any()
    now = track[:, :, 40]
    keep = ~s.reacting & np.isfinite(now[..., 0])
    keep[:, 0] = False
    np.testing.assert_allclose(s.pos[keep], now[keep], atol=1e-9)
    # reacting pedestrians whose recording is still in the scene: off their recorded place
    off_track = s.reacting & np.isfinite(now[..., 0])
    assert off_track.any()
    off = np.linalg.norm(s.pos[off_track] - now[off_track], axis=-1)
    assert np.median(off) > 0.05


def test_the_same_seed_gives_the_same_recorded_episode():
    config = SimConfig(scenario="zara1", human_model="replay")
    a, b = CrowdSim(config, 2), CrowdSim(config, 2)
    a.seed([5, 6])
    b.seed([5, 6])
    a.reset()
    b.reset()
    np.testing.assert_array_equal(a.state.track, b.state.track)
    np.testing.assert_array_equal(a.state.goal, b.state.goal)


def test_replay_needs_a_recorded_scene():
    sim = CrowdSim(SimConfig(scenario="circle_crossing", human_model="replay"), 1)
    sim.reset()
    with pytest.raises(ValueError, match="needs a recorded scene"):
        sim.step(np.zeros((1, 2)))
