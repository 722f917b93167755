"""The robot's observation as one flat float32 vector (paper Appendix A;
``docs/decisions.md``, Observation).

Layout of one observation, ``D = 6 + S * F + S`` values, ``S = H + M`` slots,
``H = max_humans``, ``M = max_obstacles``, ``F = 2 + 5 (k + 1)``:

===========  ======  ==================================================================
slice        size    content
===========  ======  ==================================================================
robot        6       ``[d_g, dp_g_x, dp_g_y, theta, v_pref, r_0]``, ``dp_g = p_g - p_0``
humans       H * F   per human, closest first: ``[r_i, r_i + r_0]`` then ``k + 1`` frames
                     ``[d, dp_x, dp_y, dv_x, dv_y]`` (current first), ``dp = p_0 - p_i``,
                     ``dv = v_0 - v_i``; zeros for padding slots
obstacles    M * F   per obstacle polygon, closest first: its boundary point nearest to the
                     robot as a static agent of radius 0: ``[0, r_0]`` then the same frames
                     (``dv = v_0``); zeros for padding slots
mask         S       1 for a real human or obstacle, 0 for padding
===========  ======  ==================================================================

Frame (PD): vectors are expressed in the robot's frame (x along its current heading; every
history frame is rotated by the current heading), which makes steering toward the goal a
simple function of ``dp_g``; ``frame="world"`` keeps world coordinates. ``theta`` is the
world heading either way.

Normalization (fixed, so every value lies in the sigma-delta input range ``[-4, 4)`` where
lava-dl's input block quantizes to steps of 1/32): metres and m/s are kept unscaled (full
1/32 resolution where it matters, near the robot); relative position vectors (``dp_g``,
``dp``) are clipped by norm to ``CLIP = 4 - 1/32`` keeping their direction, distances are
the norms of the clipped vectors, velocities are clipped per coordinate to ``±CLIP`` and
the heading is wrapped to ``[-pi, pi)``. Before an episode has ``k`` past steps the first
frame is repeated.

Obstacles (``docs/decisions.md``, Obstacles) take slots on the same agent axis as the humans,
so every network that reads humans (the spiking feature extractor's time axis, the LSTM)
reads them with no new input; ``M = 0`` (the default) is the observation of every model
trained before obstacles existed, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit, prange

from sinrl.configs import check_choice, check_range, check_types, from_mapping
from sinrl.plugins import add_entry, declare
from sinrl.sim.obstacles import nearest_points
from sinrl.sim.state import CrowdState

ROBOT_FEATURES = 6
FRAME_FEATURES = 5
CLIP = 4.0 - 1.0 / 32.0
#: the name of this layout (the features above, their order and scaling), saved in every
#: observation policy's ``policy.json``: a change of layout gets a new name, and a policy
#: saved under another one is refused instead of acting on features it never saw
LAYOUT = "sinrl-obs-v1"


FRAMES = ("robot", "world")
TARGETS = ("goal", "route")


@dataclass(frozen=True)
class RobotFeature:
    """A robot feature beyond the built-in six (``docs/extending.md``): ``obs.extra`` names
    it, and its ``size`` values per environment follow the six in the observation (so every
    policy, the energy estimate and the netx export take it as part of the robot's input).

    ``value(state) -> (E, size)``: its values from the state, in the range the spiking input
    takes (``[-4, 4)``; they are clipped there).
    """

    name: str
    summary: str
    size: int
    value: Callable[[CrowdState], np.ndarray]


#: registered robot features beyond the built-in six, by name
ROBOT_FEATURE_ENTRIES: dict[str, RobotFeature] = {}
#: the entry-point group of third-party robot features (a callable returning a RobotFeature)
PLUGIN_GROUP = "sinrl.robot_features"


def register_feature(feature: RobotFeature, replace_entry: bool = False) -> RobotFeature:
    """Add ``feature`` to :data:`ROBOT_FEATURE_ENTRIES`."""
    if isinstance(feature.size, bool) or not isinstance(feature.size, int) or feature.size < 1:
        raise ValueError(f"robot feature {feature.name!r}: size must be an integer >= 1")
    return add_entry(ROBOT_FEATURE_ENTRIES, feature, RobotFeature, "robot feature",
                     replace_entry)


declare(PLUGIN_GROUP, RobotFeature, register_feature)


@dataclass(frozen=True)
class ObservationConfig:
    """``max_humans`` slots (padding with a mask), ``max_obstacles`` slots for the nearest
    obstacles, ``history`` past frames ``k``, the coordinate ``frame`` of every vector:
    ``robot`` (x along the robot's current heading, PD) or ``world``, and the ``target`` the
    robot's goal features point to: ``goal`` (the paper's) or ``route``, the current waypoint
    of the robot's shortest route around the obstacles (a global planner's path, as a
    navigation stack gives its local policy; on open floor the route is the goal itself, so
    the observation is the same; ``docs/decisions.md``, Obstacles)."""

    max_humans: int = 9
    history: int = 2
    frame: str = "robot"
    max_obstacles: int = 0
    target: str = "goal"
    extra: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_types(self, "obs")
        check_range("max_humans", self.max_humans, 1, 1000)
        check_range("max_obstacles", self.max_obstacles, 0, 1000)
        check_range("history", self.history, 0, 100)
        check_choice("frame", self.frame, FRAMES)
        check_choice("target", self.target, TARGETS)
        for name in self.extra:
            if name not in ROBOT_FEATURE_ENTRIES:
                known = ", ".join(ROBOT_FEATURE_ENTRIES) or "none (register_feature adds one)"
                raise ValueError(f"unknown obs.extra robot feature {name!r}; registered: "
                                 f"{known}")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ObservationConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "obs")

    @property
    def human_features(self) -> int:
        """``F = 2 + 5 (k + 1)`` values per human."""
        return 2 + FRAME_FEATURES * (self.history + 1)

    @property
    def slots(self) -> int:
        """Agent slots ``S = H + M`` (humans, then obstacles)."""
        return self.max_humans + self.max_obstacles

    @property
    def robot_features(self) -> int:
        """The robot part's width: the built-in six and every ``extra`` feature's values."""
        return ROBOT_FEATURES + sum(ROBOT_FEATURE_ENTRIES[n].size for n in self.extra)

    @property
    def size(self) -> int:
        """Length ``D`` of the flat observation."""
        return self.robot_features + self.slots * (self.human_features + 1)


def split_observation(obs, config: ObservationConfig):
    """Split ``(B, D)`` observations into robot ``(B, R)`` (``R = config.robot_features``: 6
    unless ``extra`` features follow them), agents ``(B, S, F)`` (humans then obstacles),
    mask ``(B, S)``.

    Works on numpy arrays and torch tensors alike.
    """
    h, f, r = config.slots, config.human_features, config.robot_features
    robot = obs[:, :r]
    humans = obs[:, r:r + h * f].reshape(obs.shape[0], h, f)
    mask = obs[:, r + h * f:]
    return robot, humans, mask


@njit(cache=True)
def _frames(pos, vel, out):
    """Raw current frames ``(E, N-1, 5)`` of every human relative to the robot."""
    for e in range(pos.shape[0]):
        for j in range(1, pos.shape[1]):
            dx, dy = pos[e, 0, 0] - pos[e, j, 0], pos[e, 0, 1] - pos[e, j, 1]
            out[e, j - 1, 0] = math.sqrt(dx * dx + dy * dy)
            out[e, j - 1, 1] = dx
            out[e, j - 1, 2] = dy
            out[e, j - 1, 3] = vel[e, 0, 0] - vel[e, j, 0]
            out[e, j - 1, 4] = vel[e, 0, 1] - vel[e, j, 1]


def current_frames(state: CrowdState) -> np.ndarray:
    """``(E, N-1+P, 5)`` raw ``[d, dp_x, dp_y, dv_x, dv_y]`` of every human, then of every
    obstacle polygon's point nearest to the robot (no clipping; ``d = inf`` for a polygon an
    environment lacks)."""
    n_h, n_p = state.n_agents - 1, state.n_polygons
    out = np.empty((state.n_envs, n_h + n_p, FRAME_FEATURES))
    _frames(state.pos, state.vel, out)
    if n_p:
        near = np.empty((state.n_envs, n_p, 3))
        nearest_points(np.ascontiguousarray(state.pos[:, 0]), state.obstacle_vertex,
                       state.obstacle_next, state.obstacle_polygon, n_p, near)
        rel = state.pos[:, None, 0] - near[..., :2]
        out[:, n_h:, 0] = near[..., 2]
        out[:, n_h:, 1:3] = np.where(np.isfinite(near[..., 2:]), rel, 0.0)
        out[:, n_h:, 3:5] = state.vel[:, None, 0]
    return out


@njit(cache=True, inline="always")
def _clip_vec(x, y):
    n = math.sqrt(x * x + y * y)
    if n > CLIP:
        return CLIP, x * CLIP / n, y * CLIP / n
    return n, x, y


@njit(cache=True, inline="always")
def _clip(x):
    return min(max(x, -CLIP), CLIP)


@njit(cache=True, inline="always")
def _rot(x, y, c, s):
    return c * x - s * y, s * x + c * y


@njit(cache=True, parallel=True)
def _build(pos, goal, heading, v_pref, radius, present, hist, max_humans, max_obstacles,
           robot_frame, out):
    n_env, n_frames = hist.shape[0], hist.shape[1]
    n_h = pos.shape[1] - 1
    f = 2 + FRAME_FEATURES * n_frames
    mask0 = ROBOT_FEATURES + (max_humans + max_obstacles) * f
    for e in prange(n_env):
        row = out[e]
        row[:] = 0.0
        c, s = (math.cos(heading[e]), -math.sin(heading[e])) if robot_frame else (1.0, 0.0)
        gx, gy = _rot(goal[e, 0, 0] - pos[e, 0, 0], goal[e, 0, 1] - pos[e, 0, 1], c, s)
        d, gx, gy = _clip_vec(gx, gy)
        row[0], row[1], row[2] = d, gx, gy
        row[3] = (heading[e] + math.pi) % (2.0 * math.pi) - math.pi
        row[4], row[5] = v_pref[e, 0], radius[e, 0]
        order = np.argsort(hist[e, 0, :n_h, 0], kind="mergesort")
        slot = 0
        for j in order:
            if slot >= max_humans:
                break
            if not present[e, j + 1]:
                continue
            _slot(row, hist[e], j, ROBOT_FEATURES + slot * f, radius[e, j + 1], radius[e, 0],
                  c, s)
            row[mask0 + slot] = 1.0
            slot += 1
        order = np.argsort(hist[e, 0, n_h:, 0], kind="mergesort")
        slot = 0
        for j in order:
            if slot >= max_obstacles or not math.isfinite(hist[e, 0, n_h + j, 0]):
                break
            _slot(row, hist[e], n_h + j, ROBOT_FEATURES + (max_humans + slot) * f, 0.0,
                  radius[e, 0], c, s)
            row[mask0 + max_humans + slot] = 1.0
            slot += 1


@njit(cache=True, inline="always")
def _slot(row, hist, j, base, r_j, r_0, c, s):
    """Write agent ``j``'s radii and frames (history ``(k + 1, N', 5)``) at ``row[base:]``."""
    row[base] = r_j
    row[base + 1] = r_j + r_0
    for k in range(hist.shape[0]):
        o = base + 2 + FRAME_FEATURES * k
        px, py = _rot(hist[k, j, 1], hist[k, j, 2], c, s)
        d, px, py = _clip_vec(px, py)
        row[o], row[o + 1], row[o + 2] = d, px, py
        vx, vy = _rot(hist[k, j, 3], hist[k, j, 4], c, s)
        row[o + 3] = _clip(vx)
        row[o + 4] = _clip(vy)


def build_observation(state: CrowdState, history: np.ndarray, config: ObservationConfig,
                      given: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
    """``(E, D)`` float32 observations from the state and its frame history.

    Args:
        history: ``(E, k + 1, N - 1 + P, 5)`` raw frames, current first (see
            :func:`push_frames`).
        given: values of ``extra`` robot features the caller already computed (the env's
            residual base), used instead of their entries' ``value``.
    """
    out = np.empty((state.n_envs, config.size - config.robot_features + ROBOT_FEATURES),
                   np.float32)  # the built-in layout; the extra features go in after the six
    goal = state.targets() if config.target == "route" else state.goal
    _build(state.pos, goal, state.heading, state.v_pref, state.radius, state.present,
           history, config.max_humans, config.max_obstacles, config.frame == "robot", out)
    if not config.extra:
        return out
    given = given or {}
    extra = [np.clip(np.asarray(given[n] if n in given else ROBOT_FEATURE_ENTRIES[n].value(state),
                                np.float32).reshape(state.n_envs, -1), -4.0, CLIP)
             for n in config.extra]
    return np.concatenate([out[:, :ROBOT_FEATURES], *extra, out[:, ROBOT_FEATURES:]], axis=1)


def push_frames(history: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """New history with ``frames`` ``(E, N-1, 5)`` in front and the oldest frame dropped."""
    new = np.empty_like(history)
    new[:, 1:] = history[:, :-1]
    new[:, 0] = frames
    return new


def fresh_history(frames: np.ndarray, history: int) -> np.ndarray:
    """``(E, k + 1, N - 1, 5)`` history repeating the first ``frames`` (episode start)."""
    return np.repeat(frames[:, None], history + 1, axis=1)
