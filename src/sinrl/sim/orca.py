"""Batched ORCA (van den Berg et al. 2011) for every agent of every environment.

Written by hand with numba because RVO2 (and its binding ``pyrvo``) steps one simulator at a
time from Python; here one call computes the new velocities of all ``(E, N)`` agents in
compiled code. The algorithm follows RVO2's ``Agent::computeNewVelocity`` line by line (agents
only, no static obstacles): the ``max_neighbors`` nearest agents within ``neighbor_dist`` give
one ORCA half-plane each, then linear programs 2 and 3 find the velocity closest to the
preferred one. ``pyrvo`` is the test oracle (``tests/sim/test_orca.py``).

Social extension (``docs/decisions.md``, Simulation): agent ``i`` avoids agent ``j`` with the
combined radius ``r_i + r_prox_i + r_j``, so every human keeps its own proxemic radius; with
``r_prox = 0`` it is plain ORCA.

Awareness of the robot (:mod:`sinrl.sim.awareness`): human ``i`` takes the share
``c = awareness[e, i]`` of the avoidance toward the robot (agent 0) instead of RVO2's fixed
half, and keeps the proxemic zone ``2 c r_prox_i`` from it (its full zone at 0.5); at 0 the
robot is not one of its neighbours at all. Human-human pairs take half. When the robot plans
with ORCA (``first=0``), ``awareness[e, 0]`` is its own share toward every human (0.5:
reciprocal; 1: it assumes the humans will not avoid it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

RVO_EPSILON = 1e-5


@njit(cache=True, inline="always")
def _det(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


@njit(cache=True)
def _lp1(px, py, dx, dy, n, radius, ox, oy, direction_opt, rx, ry):
    """Optimize on line ``n`` subject to lines ``0..n-1`` and the speed circle."""
    dot = px[n] * dx[n] + py[n] * dy[n]
    disc = dot * dot + radius * radius - (px[n] * px[n] + py[n] * py[n])
    if disc < 0.0:
        return False, rx, ry
    s = math.sqrt(disc)
    t_left = -dot - s
    t_right = -dot + s
    for i in range(n):
        den = _det(dx[n], dy[n], dx[i], dy[i])
        num = _det(dx[i], dy[i], px[n] - px[i], py[n] - py[i])
        if abs(den) <= RVO_EPSILON:
            if num < 0.0:
                return False, rx, ry
            continue
        t = num / den
        if den >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False, rx, ry
    if direction_opt:
        t = t_right if ox * dx[n] + oy * dy[n] > 0.0 else t_left
    else:
        t = dx[n] * (ox - px[n]) + dy[n] * (oy - py[n])
        t = min(max(t, t_left), t_right)
    return True, px[n] + t * dx[n], py[n] + t * dy[n]


@njit(cache=True)
def _lp2(px, py, dx, dy, m, radius, ox, oy, direction_opt):
    """Returns ``(index of the first failing line or m, vx, vy)``."""
    if direction_opt:
        rx, ry = ox * radius, oy * radius
    elif ox * ox + oy * oy > radius * radius:
        norm = math.sqrt(ox * ox + oy * oy)
        rx, ry = ox / norm * radius, oy / norm * radius
    else:
        rx, ry = ox, oy
    for i in range(m):
        if _det(dx[i], dy[i], px[i] - rx, py[i] - ry) > 0.0:
            ok, nx, ny = _lp1(px, py, dx, dy, i, radius, ox, oy, direction_opt, rx, ry)
            if not ok:
                return i, rx, ry
            rx, ry = nx, ny
    return m, rx, ry


@njit(cache=True)
def _lp3(px, py, dx, dy, m, begin, radius, rx, ry, qpx, qpy, qdx, qdy):
    """Least-violating velocity when the ORCA constraints are infeasible."""
    distance = 0.0
    for i in range(begin, m):
        if _det(dx[i], dy[i], px[i] - rx, py[i] - ry) > distance:
            k = 0
            for j in range(i):
                determinant = _det(dx[i], dy[i], dx[j], dy[j])
                if abs(determinant) <= RVO_EPSILON:
                    if dx[i] * dx[j] + dy[i] * dy[j] > 0.0:
                        continue
                    qpx[k] = 0.5 * (px[i] + px[j])
                    qpy[k] = 0.5 * (py[i] + py[j])
                else:
                    f = _det(dx[j], dy[j], px[i] - px[j], py[i] - py[j]) / determinant
                    qpx[k] = px[i] + f * dx[i]
                    qpy[k] = py[i] + f * dy[i]
                ex, ey = dx[j] - dx[i], dy[j] - dy[i]
                norm = math.sqrt(ex * ex + ey * ey)
                qdx[k] = ex / norm
                qdy[k] = ey / norm
                k += 1
            fail, nx, ny = _lp2(qpx, qpy, qdx, qdy, k, radius, -dy[i], dx[i], True)
            if fail >= k:
                rx, ry = nx, ny
            distance = _det(dx[i], dy[i], px[i] - rx, py[i] - ry)
    return rx, ry


@njit(cache=True)
def _nearest(pos, i, neighbor_dist, nb_d, nb_j, skip_robot):
    """RVO2's sorted insertion of the nearest neighbours of agent ``i``; returns the count.

    ``skip_robot``: agent 0 is not a neighbour (a human that does not see the robot)."""
    count = 0
    cap = nb_d.shape[0]
    range_sq = neighbor_dist * neighbor_dist
    for j in range(pos.shape[0]):
        if j == i or (skip_robot and j == 0):
            continue
        ddx = pos[i, 0] - pos[j, 0]
        ddy = pos[i, 1] - pos[j, 1]
        dsq = ddx * ddx + ddy * ddy
        if dsq < range_sq:
            if count < cap:
                count += 1
            k = count - 1
            while k > 0 and dsq < nb_d[k - 1]:
                nb_d[k] = nb_d[k - 1]
                nb_j[k] = nb_j[k - 1]
                k -= 1
            nb_d[k] = dsq
            nb_j[k] = j
            if count == cap:
                range_sq = nb_d[count - 1]
    return count


@njit(cache=True)
def _orca_line(pix, piy, vix, viy, pjx, pjy, vjx, vjy, combined, share, inv_th, inv_dt):
    """ORCA half-plane of one neighbour: ``(point_x, point_y, dir_x, dir_y)``; ``share`` is
    agent ``i``'s part of the avoidance (RVO2: 0.5)."""
    rpx, rpy = pjx - pix, pjy - piy
    rvx, rvy = vix - vjx, viy - vjy
    dist_sq = rpx * rpx + rpy * rpy
    comb_sq = combined * combined
    if dist_sq > comb_sq:
        wx, wy = rvx - inv_th * rpx, rvy - inv_th * rpy
        w_sq = wx * wx + wy * wy
        dot = wx * rpx + wy * rpy
        if dot < 0.0 and dot * dot > comb_sq * w_sq:
            w_len = math.sqrt(w_sq)
            ux, uy = wx / w_len, wy / w_len
            ldx, ldy = uy, -ux
            scale = combined * inv_th - w_len
            u_x, u_y = scale * ux, scale * uy
        else:
            leg = math.sqrt(dist_sq - comb_sq)
            if _det(rpx, rpy, wx, wy) > 0.0:
                ldx = (rpx * leg - rpy * combined) / dist_sq
                ldy = (rpx * combined + rpy * leg) / dist_sq
            else:
                ldx = -(rpx * leg + rpy * combined) / dist_sq
                ldy = -(-rpx * combined + rpy * leg) / dist_sq
            proj = rvx * ldx + rvy * ldy
            u_x, u_y = proj * ldx - rvx, proj * ldy - rvy
    else:
        wx, wy = rvx - inv_dt * rpx, rvy - inv_dt * rpy
        w_len = math.sqrt(wx * wx + wy * wy)
        ux, uy = wx / w_len, wy / w_len
        ldx, ldy = uy, -ux
        scale = combined * inv_dt - w_len
        u_x, u_y = scale * ux, scale * uy
    return vix + share * u_x, viy + share * u_y, ldx, ldy


@njit(cache=True, parallel=True)
def orca_velocities(pos, vel, radius, proxemic, awareness, pref_vel, max_speed, first,
                    neighbor_dist, max_neighbors, time_horizon, dt, out):
    """New ORCA velocities of agents ``first..N-1`` of every environment, written to ``out``.

    Args:
        pos, vel, pref_vel: ``(E, N, 2)`` positions, current and preferred velocities.
        radius, proxemic, max_speed: ``(E, N)`` body radius, proxemic radius, speed limit.
        awareness: ``(E, N)`` each human's share of the avoidance toward agent 0; column 0:
            agent 0's own share toward the humans.
        first: agents with a smaller index (the robot, ``first=1``) are avoided, not moved.
        out: ``(E, N, 2)``; only ``out[:, first:]`` is written.
    """
    n_env, n_agents = pos.shape[0], pos.shape[1]
    inv_th = 1.0 / time_horizon
    inv_dt = 1.0 / dt
    for e in prange(n_env):
        nb_d = np.empty(max_neighbors)
        nb_j = np.empty(max_neighbors, np.int64)
        px, py = np.empty(max_neighbors), np.empty(max_neighbors)
        dx, dy = np.empty(max_neighbors), np.empty(max_neighbors)
        qpx, qpy = np.empty(max_neighbors), np.empty(max_neighbors)
        qdx, qdy = np.empty(max_neighbors), np.empty(max_neighbors)
        p, v = pos[e], vel[e]
        for i in range(first, n_agents):
            to_robot = awareness[e, i]  # agent 0 (the robot, when it plans): its own share
            count = _nearest(p, i, neighbor_dist, nb_d, nb_j, to_robot <= 0.0)
            reach = radius[e, i] + proxemic[e, i]
            for n in range(count):
                j = nb_j[n]
                share, combined = 0.5 if i > 0 else to_robot, reach + radius[e, j]
                if j == 0:  # the robot: the human's share, and its zone scaled alike
                    share = to_robot
                    combined = radius[e, i] + proxemic[e, i] * (2.0 * to_robot) + radius[e, 0]
                px[n], py[n], dx[n], dy[n] = _orca_line(
                    p[i, 0], p[i, 1], v[i, 0], v[i, 1], p[j, 0], p[j, 1], v[j, 0], v[j, 1],
                    combined, share, inv_th, inv_dt)
            speed = max_speed[e, i]
            fail, rx, ry = _lp2(px, py, dx, dy, count, speed,
                                pref_vel[e, i, 0], pref_vel[e, i, 1], False)
            if fail < count:
                rx, ry = _lp3(px, py, dx, dy, count, fail, speed, rx, ry, qpx, qpy, qdx, qdy)
            out[e, i, 0] = rx
            out[e, i, 1] = ry
