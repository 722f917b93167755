"""One batched simulation step: ``step(state, command, config) -> (state, events)``.

Order inside a step (all envs at once, docs/decisions.md, Simulation):

1. every human picks a new velocity with its motion model (an entry of
   :data:`sinrl.sim.motion.MOTION_MODELS`) from the current state, the robot's current
   velocity included (simultaneous decisions);
2. the robot turns by ``dtheta`` then drives ``v`` along its new heading (unicycle);
3. robot-human and robot-obstacle collisions are checked along the straight motion of the
   step (swept);
4. positions advance by ``velocity * dt``; episode statistics are updated
   (:func:`_statistics`);
5. the event is ``collision`` (a human) > ``collision_obstacle`` > ``goal`` > ``timeout`` >
   ``running``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sinrl.sim.config import SimConfig
from sinrl.sim.motion import get_model
from sinrl.sim.obstacles import swept_wall_distance
from sinrl.sim.routes import advance_routes
from sinrl.sim.state import CrowdState

RUNNING, GOAL, COLLISION, TIMEOUT, OBSTACLE = 0, 1, 2, 3, 4
EVENT_NAMES = ("running", "goal", "collision", "timeout", "collision_obstacle")
#: the outcome names of the events that end an episode in a collision
COLLISION_OUTCOMES = ("collision", "collision_obstacle")


def outcome_class(outcome: str) -> str:
    """``goal``, ``collision`` (with a human or an obstacle) or ``timeout``: the three
    classes whose rates sum to 100 (``running`` stays itself)."""
    return "collision" if outcome in COLLISION_OUTCOMES else outcome


@njit(cache=True)
def wrap_angle(angle):
    """Angles (a float or an array) wrapped to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def unicycle(x, y, heading, v, dtheta, dt):
    """Unicycle update: turn by ``dtheta``, then move ``v * dt`` along the new heading.

    Returns ``(x, y, heading, vx, vy)`` with the heading wrapped to ``[-pi, pi)``.
    """
    th = wrap_angle(heading + dtheta)
    vx, vy = v * math.cos(th), v * math.sin(th)
    return x + vx * dt, y + vy * dt, th, vx, vy


@njit(cache=True)
def swept_distance(rx, ry, qx, qy, dt):
    """Smallest distance over ``s in [0, dt]`` of the relative motion ``(rx, ry) + s (qx, qy)``."""
    qq = qx * qx + qy * qy
    s = 0.0
    if qq > 0.0:
        s = min(max(-(rx * qx + ry * qy) / qq, 0.0), dt)
    dx, dy = rx + s * qx, ry + s * qy
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _swept_distances(rel, rel_vel, dt, out):
    for m in range(rel.shape[0]):
        out[m] = swept_distance(rel[m, 0], rel[m, 1], rel_vel[m, 0], rel_vel[m, 1], dt)


def swept_distances(rel: np.ndarray, rel_vel: np.ndarray, dt: float) -> np.ndarray:
    """:func:`swept_distance` of every relative position and velocity ``(..., 2)``: the
    collision check of the step, for predicted motions (``(...)`` out)."""
    rel2 = np.ascontiguousarray(rel, dtype=np.float64).reshape(-1, 2)
    out = np.empty(len(rel2))
    _swept_distances(rel2, np.ascontiguousarray(rel_vel, dtype=np.float64).reshape(-1, 2),
                     dt, out)
    return out.reshape(rel.shape[:-1])


@njit(cache=True)
def preferred_velocities(pos, goal, v_pref, dt, out):
    """``(E, N, 2)`` velocity toward the goal at ``v_pref``, slowed so as not to overshoot."""
    for e in range(pos.shape[0]):
        for i in range(pos.shape[1]):
            dx, dy = goal[e, i, 0] - pos[e, i, 0], goal[e, i, 1] - pos[e, i, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-9:
                out[e, i, 0] = 0.0
                out[e, i, 1] = 0.0
            else:
                s = min(v_pref[e, i], d / dt) / d
                out[e, i, 0] = dx * s
                out[e, i, 1] = dy * s


@njit(cache=True)
def _statistics(e, pos, vel, goal, radius, proxemic, v_pref, x, y, pv_count, inside,
                speed_dev_sum, speed_dev_n, human_overlaps, goal_tolerance, interaction_radius):
    """Episode statistics of env ``e`` after its positions advanced (the robot at
    ``(x, y)``): proxemic entries, human speed deviation near the robot, human overlaps."""
    n = pos.shape[1]
    for j in range(1, n):
        dx, dy = pos[e, j, 0] - x, pos[e, j, 1] - y
        d = math.sqrt(dx * dx + dy * dy)
        now_inside = d - radius[e, 0] - radius[e, j] < proxemic[e, j]
        if now_inside and not inside[e, j]:
            pv_count[e] += 1
        inside[e, j] = now_inside
        at_goal = ((goal[e, j, 0] - pos[e, j, 0]) ** 2 + (goal[e, j, 1] - pos[e, j, 1]) ** 2
                   <= goal_tolerance * goal_tolerance)
        if d < interaction_radius and not at_goal:
            speed = math.sqrt(vel[e, j, 0] ** 2 + vel[e, j, 1] ** 2)
            speed_dev_sum[e] += abs(speed - v_pref[e, j])
            speed_dev_n[e] += 1
        for k in range(j + 1, n):
            hx, hy = pos[e, j, 0] - pos[e, k, 0], pos[e, j, 1] - pos[e, k, 1]
            if hx * hx + hy * hy <= (radius[e, j] + radius[e, k]) ** 2:
                human_overlaps[e] += 1


@njit(cache=True, parallel=True)
def _advance(pos, vel, goal, radius, proxemic, v_pref, heading, steps, path_length, min_gap,
             pv_count, inside, speed_dev_sum, speed_dev_n, human_overlaps, command, dt,
             goal_tolerance, time_limit, interaction_radius, vertex, nxt, events):
    """Steps 2-5 of the module docstring, in place; ``vel[:, 1:]`` already holds the new
    human velocities."""
    n_env, n = pos.shape[0], pos.shape[1]
    for e in prange(n_env):
        x0, y0 = pos[e, 0, 0], pos[e, 0, 1]
        x, y, th, vx, vy = unicycle(x0, y0, heading[e], command[e, 0], command[e, 1], dt)
        heading[e] = th
        vel[e, 0, 0], vel[e, 0, 1] = vx, vy
        collided = False
        for j in range(1, n):
            d = swept_distance(pos[e, j, 0] - x0, pos[e, j, 1] - y0,
                               vel[e, j, 0] - vx, vel[e, j, 1] - vy, dt)
            gap = d - radius[e, 0] - radius[e, j]
            min_gap[e] = min(min_gap[e], gap)
            if gap <= 0.0:
                collided = True
        walled = swept_wall_distance(vertex[e], nxt[e], x0, y0, x, y) <= radius[e, 0]
        for j in range(n):
            pos[e, j, 0] += vel[e, j, 0] * dt
            pos[e, j, 1] += vel[e, j, 1] * dt
        steps[e] += 1
        path_length[e] += command[e, 0] * dt
        _statistics(e, pos, vel, goal, radius, proxemic, v_pref, x, y, pv_count, inside,
                    speed_dev_sum, speed_dev_n, human_overlaps, goal_tolerance,
                    interaction_radius)
        gx, gy = goal[e, 0, 0] - x, goal[e, 0, 1] - y
        if collided:
            events[e] = COLLISION
        elif walled:
            events[e] = OBSTACLE
        elif gx * gx + gy * gy <= goal_tolerance * goal_tolerance:
            events[e] = GOAL
        elif steps[e] >= time_limit:
            events[e] = TIMEOUT
        else:
            events[e] = RUNNING


def check_command(command: np.ndarray, n_envs: int) -> np.ndarray:
    """Validate a ``(E, 2)`` command array; raise ``ValueError`` on a bad shape or NaN/inf."""
    command = np.asarray(command, dtype=np.float64)
    if command.shape != (n_envs, 2):
        raise ValueError(f"command must have shape ({n_envs}, 2), got {command.shape}")
    if not np.all(np.isfinite(command)):
        bad = np.argwhere(~np.isfinite(command))[0]
        raise ValueError(f"command must be finite, got {command[tuple(bad)]} at index "
                         f"{tuple(int(b) for b in bad)}")
    return command


def model_velocities(state: CrowdState, config: SimConfig, model: str | None = None,
                     first: int = 1, last: int | None = None) -> np.ndarray:
    """``(E, N, 2)`` new velocities of agents ``first..last-1`` (``last``: all) under a
    motion model (an entry of :data:`~sinrl.sim.motion.MOTION_MODELS`; the config's human
    model by default); the other rows keep their current velocity. Each agent heads for its
    goal at ``v_pref`` and keeps ``radius + proxemic`` from the others' bodies and its body
    from the obstacles; each human yields to the robot by its ``awareness``."""
    pref = np.empty_like(state.pos)
    preferred_velocities(state.pos, state.targets(), state.v_pref, config.dt, pref)
    out = state.vel.copy()
    last = state.n_agents if last is None else last
    get_model(model or config.human_model).velocities(state, config, pref, first, last, out)
    return out


def human_velocities(state: CrowdState, config: SimConfig) -> np.ndarray:
    """``(E, N, 2)`` new human velocities (row 0, the robot, left at its current value)."""
    return model_velocities(state, config)


def step(state: CrowdState, command: np.ndarray,
         config: SimConfig) -> tuple[CrowdState, np.ndarray]:
    """Advance every environment by one step of ``config.dt``.

    Args:
        state: current state (not modified).
        command: ``(E, 2)`` robot commands ``(v, dtheta)``; ``v`` is clipped to
            ``[0, v_pref]`` and ``dtheta`` to ``[-max_dtheta, max_dtheta]``.

    Returns:
        The new state and ``(E,)`` int8 events (indices into :data:`EVENT_NAMES`).
    """
    command = check_command(command, state.n_envs).copy()
    np.clip(command[:, 0], 0.0, state.v_pref[:, 0], out=command[:, 0])
    np.clip(command[:, 1], -config.max_dtheta, config.max_dtheta, out=command[:, 1])
    new = state.copy()
    new.vel = human_velocities(state, config)
    events = np.empty(state.n_envs, np.int8)
    _advance(new.pos, new.vel, new.goal, new.radius, new.proxemic, new.v_pref, new.heading,
             new.steps, new.path_length, new.min_gap, new.pv_count, new.inside,
             new.speed_dev_sum, new.speed_dev_n, new.human_overlaps, command, config.dt,
             config.goal_tolerance, config.time_limit, config.interaction_radius,
             new.obstacle_vertex, new.obstacle_next, events)
    if new.route.shape[2]:
        lost = np.zeros(new.route_index.shape, np.bool_)
        advance_routes(new.pos, new.route, new.route_index, new.obstacle_vertex,
                       new.obstacle_next, new.radius, lost)
        for e in np.flatnonzero(lost.any(axis=1)).tolist():  # pushed off: a new route
            new.plan(e, np.flatnonzero(lost[e]))
    update = get_model(config.human_model).update
    if update is not None:
        update(new, config)
    return new, events
