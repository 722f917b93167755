"""Recorded crowds: pedestrians replayed along their ETH/UCY trajectories
(``docs/recorded.md``).

A scene's track file (``sinrl/data/ethucy/<scene>.npz``, written by
``tools/convert_ethucy.py``) holds one row per annotated position: ``recording``, ``time``
(s), ``ped``, ``xy`` (m). :class:`Scene` turns it into tracks, and :func:`sample_replay`
draws an episode:

* a window of ``time_limit`` steps of one recording, uniform over the recording;
* the robot's start and goal ``U(8, 12)`` m apart, along or across the scene's dominant flow
  (the principal axis of the pedestrians' velocities; each half of the episodes), centred
  uniformly in the central 80 % of the recorded area, both inside the scene's outline, the
  start at least :data:`START_CLEARANCE` from every pedestrian present then (redrawn, with
  the window, until one fits);
* every pedestrian of the window gets a slot: slots hold tracks one after the other (greedy
  interval scheduling), so a scene needs as many humans as pedestrians overlap at most
  (:attr:`Scene.slots`). A slot's track is ``(S + 1, 2)`` positions at the simulator's steps,
  interpolated linearly between the annotations (2.5 Hz), NaN while no pedestrian fills it.

The outline (:attr:`Scene.walls`) is made from the data alone, since the recordings come
without maps: the box of the 0.5-99.5 % positions, grown by 0.5 m; each of its four sides is
a wall unless pedestrians enter or leave the recording through it (more than 2 % of the
tracks' ends within 1 m of it): a side no one walks through is a building front or a kerb.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

#: the track files' folder in the package
DATA = "data/ethucy"
SCENES = ("eth", "hotel", "univ", "zara1", "zara2")
#: how far the robot starts from any pedestrian present (m, centre to centre)
START_CLEARANCE = 1.5
#: the robot's start-goal distance (m)
TRIP = (8.0, 12.0)
#: draws of window and robot before an episode is given up
MAX_TRIES = 200
OPEN_SIDE_SHARE = 0.02


@dataclass(frozen=True)
class Track:
    """One pedestrian of one recording: ``time (T,)`` seconds, ``xy (T, 2)`` metres."""

    recording: int
    ped: int
    time: np.ndarray
    xy: np.ndarray

    @property
    def start(self) -> float:
        return float(self.time[0])

    @property
    def end(self) -> float:
        return float(self.time[-1])


def read_tracks(path: str | Path) -> list[Track]:
    """The tracks of a track file (``docs/recorded.md``), each sorted by time."""
    with np.load(path) as data:
        rec, time, ped, xy = (data[k] for k in ("recording", "time", "ped", "xy"))
    tracks = []
    keys = np.stack([rec.astype(np.int64), ped.astype(np.int64)], axis=1)
    for r, p in np.unique(keys, axis=0):
        m = (rec == r) & (ped == p)
        order = np.argsort(time[m], kind="stable")
        if m.sum() >= 2:  # one annotation gives no motion
            tracks.append(Track(int(r), int(p), time[m][order].astype(np.float64),
                                xy[m][order].astype(np.float64)))
    return tracks


def read_sgan(path: str | Path) -> np.ndarray:
    """``(K, 4)`` rows ``frame, ped, x, y`` of a Social-GAN text file (whitespace-separated,
    one annotation a line)."""
    rows = np.loadtxt(path, ndmin=2)
    if rows.shape[1] != 4:
        raise ValueError(f"{path}: expected 4 columns (frame ped x y), got {rows.shape[1]}")
    return rows


class Scene:
    """One recorded scene: its tracks, outline, dominant flow and slot count."""

    def __init__(self, name: str, tracks: list[Track]) -> None:
        if not tracks:
            raise ValueError(f"scene {name!r} has no track")
        self.name = name
        self.tracks = tracks
        points = np.concatenate([t.xy for t in tracks])
        lo, hi = np.percentile(points, 0.5, axis=0) - 0.5, np.percentile(points, 99.5, axis=0) + 0.5
        self.box = (lo, hi)
        self.core = (np.percentile(points, 10, axis=0), np.percentile(points, 90, axis=0))
        self.walls = self._outline(lo, hi)
        self.axis = self._dominant_flow()
        self.recordings = sorted({t.recording for t in tracks})
        self.slots = max(self._overlap(r) for r in self.recordings)

    def _outline(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, ...]:
        ends = np.concatenate([np.stack([t.xy[0], t.xy[-1]]) for t in self.tracks])
        sides = (((lo[0], lo[1]), (hi[0], lo[1]), 1, lo[1]),
                 ((hi[0], lo[1]), (hi[0], hi[1]), 0, hi[0]),
                 ((hi[0], hi[1]), (lo[0], hi[1]), 1, hi[1]),
                 ((lo[0], hi[1]), (lo[0], lo[1]), 0, lo[0]))
        walls = []
        for a, b, coord, at in sides:
            if np.mean(np.abs(ends[:, coord] - at) < 1.0) <= OPEN_SIDE_SHARE:
                walls.append(np.array([a, b], dtype=np.float64))
        return tuple(walls)

    def _dominant_flow(self) -> np.ndarray:
        steps = np.concatenate([np.diff(t.xy, axis=0) for t in self.tracks])
        steps = steps[np.linalg.norm(steps, axis=1) > 1e-6]
        _, vectors = np.linalg.eigh(steps.T @ steps)
        return vectors[:, -1]

    def _overlap(self, recording: int) -> int:
        events = sorted([(t.start, 1) for t in self.tracks if t.recording == recording]
                        + [(t.end, -1) for t in self.tracks if t.recording == recording],
                        key=lambda ev: (ev[0], -ev[1]))
        now = best = 0
        for _, step in events:
            now += step
            best = max(best, now)
        return best

    def span(self, recording: int) -> tuple[float, float]:
        times = [(t.start, t.end) for t in self.tracks if t.recording == recording]
        return min(s for s, _ in times), max(e for _, e in times)


@cache
def load_scene(name: str) -> Scene:
    """The packaged scene ``name`` (one of :data:`SCENES`), read once per process."""
    if name not in SCENES:
        raise ValueError(f"unknown recorded scene {name!r}; valid choices: {', '.join(SCENES)}")
    path = resources.files("sinrl").joinpath(f"{DATA}/{name}.npz")
    with resources.as_file(path) as p:
        return Scene(name, read_tracks(p))


def _positions(track: Track, times: np.ndarray) -> np.ndarray:
    """``(len(times), 2)`` positions of ``track``, NaN outside it."""
    out = np.full((len(times), 2), np.nan)
    inside = (times >= track.start) & (times <= track.end)
    for c in range(2):
        out[inside, c] = np.interp(times[inside], track.time, track.xy[:, c])
    return out


def window_tracks(scene: Scene, recording: int, t0: float, steps: int, dt: float,
                  slots: int) -> np.ndarray:
    """``(slots, steps + 1, 2)`` positions of the pedestrians of ``[t0, t0 + steps dt]``,
    one slot after another in each slot (NaN: empty)."""
    times = t0 + dt * np.arange(steps + 1)
    out = np.full((slots, steps + 1, 2), np.nan)
    free_at = np.full(slots, -np.inf)
    chosen = [t for t in scene.tracks if t.recording == recording
              and t.end >= times[0] and t.start <= times[-1]]
    for track in sorted(chosen, key=lambda t: t.start):
        pos = _positions(track, times)
        seen = np.flatnonzero(np.isfinite(pos[:, 0]))
        if seen.size == 0:
            continue
        slot = int(np.argmin(free_at))
        if free_at[slot] > seen[0]:
            continue  # more pedestrians at once than slots: this one is left out
        out[slot, seen] = pos[seen]
        free_at[slot] = seen[-1] + 1
    return out


def robot_trip(scene: Scene, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A start and goal ``TRIP`` apart, along or across the dominant flow, inside the
    scene.s core (the caller checks the box, :func:`inside_box`)."""
    clo, chi = scene.core
    along = scene.axis if rng.random() < 0.5 else np.array([-scene.axis[1], scene.axis[0]])
    length = rng.uniform(*TRIP)
    centre = clo + (chi - clo) * rng.random(2)
    sign = 1.0 if rng.random() < 0.5 else -1.0
    start = centre - sign * 0.5 * length * along
    goal = centre + sign * 0.5 * length * along
    return start, goal


def inside_box(scene: Scene, point: np.ndarray, margin: float = 0.5) -> bool:
    lo, hi = scene.box
    return bool(np.all(point >= lo + margin) and np.all(point <= hi - margin))


def sample_episode(scene: Scene, rng: np.random.Generator, steps: int, dt: float,
                   slots: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One episode: the robot's start and goal and the humans' ``(slots, steps + 1, 2)``
    tracks (module docstring); ``ValueError`` when no draw fits."""
    duration = steps * dt
    for _ in range(MAX_TRIES):
        recording = scene.recordings[int(rng.integers(len(scene.recordings)))]
        first, last = scene.span(recording)
        t0 = first + max(last - first - duration, 0.0) * rng.random()
        start, goal = robot_trip(scene, rng)
        if not (inside_box(scene, start) and inside_box(scene, goal)):
            continue
        tracks = window_tracks(scene, recording, t0, steps, dt, slots)
        now = tracks[:, 0]
        near = np.linalg.norm(now[np.isfinite(now[:, 0])] - start, axis=1)
        if near.size == 0 or near.min() >= START_CLEARANCE:
            return start, goal, tracks
    raise ValueError(f"no robot trip fits scene {scene.name!r} in {MAX_TRIES} draws")


def track_speeds(tracks: np.ndarray, dt: float, fallback: float) -> np.ndarray:
    """``(slots,)`` mean recorded speed of each slot (``fallback`` for an empty one)."""
    step = np.linalg.norm(np.diff(tracks, axis=1), axis=-1) / dt
    known = np.isfinite(step)
    count = known.sum(axis=1)
    speed = np.where(known, step, 0.0).sum(axis=1) / np.maximum(count, 1)
    return np.where((count > 0) & (speed > 0.05), speed, fallback)


def last_positions(tracks: np.ndarray) -> np.ndarray:
    """``(slots, 2)``: where each slot's first pedestrian leaves the window (NaN: empty)."""
    out = np.full((tracks.shape[0], 2), np.nan)
    for i, track in enumerate(tracks):
        seen = np.flatnonzero(np.isfinite(track[:, 0]))
        if seen.size:
            gap = np.flatnonzero(np.diff(seen) > 1)
            out[i] = track[seen[gap[0]] if gap.size else seen[-1]]
    return out


def heading_to(start: np.ndarray, goal: np.ndarray) -> float:
    d = goal - start
    return float(math.atan2(d[1], d[0]))
