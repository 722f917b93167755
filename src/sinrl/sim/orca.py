"""Batched ORCA (van den Berg et al. 2011) for every agent of every environment.

Written by hand with numba because RVO2 (and its binding ``pyrvo``) steps one simulator at a
time from Python; here one call computes the new velocities of all ``(E, N)`` agents in
compiled code. The algorithm follows RVO2's ``Agent::computeNewVelocity`` line by line: every
obstacle edge within ``time_horizon_obst * max_speed + radius`` that faces the agent gives an
obstacle half-plane (:func:`_obstacle_lines`, RVO2's legs, cut-off line and foreign legs), the
``max_neighbors`` nearest agents within ``neighbor_dist`` give one ORCA half-plane each, then
linear programs 2 and 3 find the velocity closest to the preferred one, the obstacle lines
kept as hard constraints. RVO2 finds the obstacle edges with a kd-tree; here every edge is
tested (scenes have tens of edges), which selects the same edges. ``pyrvo`` is the test
oracle (``tests/sim/test_orca.py``, with and without obstacles).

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

from sinrl.sim.obstacles import dist_sq_point_segment, left_of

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
def _lp3(px, py, dx, dy, m, n_obst, begin, radius, rx, ry, qpx, qpy, qdx, qdy):
    """Least-violating velocity when the ORCA constraints are infeasible; the first
    ``n_obst`` lines (obstacles) stay hard constraints."""
    distance = 0.0
    for i in range(begin, m):
        if _det(dx[i], dy[i], px[i] - rx, py[i] - ry) > distance:
            for k in range(n_obst):
                qpx[k], qpy[k], qdx[k], qdy[k] = px[k], py[k], dx[k], dy[k]
            k = n_obst
            for j in range(n_obst, i):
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


@njit(cache=True, inline="always")
def _insert(keys, values, k, key, value):
    """Insert ``(key, value)`` at slot ``k`` of the sorted ``keys`` (RVO2's insertion: ties
    keep their order), shifting the larger ones up."""
    while k > 0 and key < keys[k - 1]:
        keys[k] = keys[k - 1]
        values[k] = values[k - 1]
        k -= 1
    keys[k] = key
    values[k] = value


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
            _insert(nb_d, nb_j, count - 1, dsq, j)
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


@njit(cache=True)
def _obstacle_neighbors(vertex, nxt, ax, ay, range_sq, nb_d, nb_v):
    """RVO2's obstacle neighbours of an agent at ``(ax, ay)``: the edges within
    ``sqrt(range_sq)`` whose right side the agent is on, nearest first; returns the count."""
    count = 0
    for v in range(vertex.shape[0]):
        w = nxt[v]
        if w < 0 or left_of(vertex[v, 0], vertex[v, 1], vertex[w, 0], vertex[w, 1], ax, ay) >= 0.0:
            continue
        dsq = dist_sq_point_segment(vertex[v, 0], vertex[v, 1], vertex[w, 0], vertex[w, 1],
                                    ax, ay)
        if dsq < range_sq:
            _insert(nb_d, nb_v, count, dsq, v)
            count += 1
    return count


@njit(cache=True)
def _leg(rx, ry, dist_sq, radius, left):
    """Unit direction of the tangent from the agent to a vertex's circle (left or right)."""
    leg = math.sqrt(max(dist_sq - radius * radius, 0.0))
    if left:
        return (rx * leg - ry * radius) / dist_sq, (rx * radius + ry * leg) / dist_sq
    return (rx * leg + ry * radius) / dist_sq, (-rx * radius + ry * leg) / dist_sq


@njit(cache=True, inline="always")
def _cutoff_line(vx, vy, cx, cy, reach):
    """The line on a cut-off circle (centre ``c``, radius ``reach``) facing velocity ``v``."""
    wx, wy = vx - cx, vy - cy
    norm = math.sqrt(wx * wx + wy * wy)
    ux, uy = wx / norm, wy / norm
    return cx + reach * ux, cy + reach * uy, uy, -ux


@njit(cache=True)
def _obstacle_lines(vertex, nxt, prv, convex, direction, ax, ay, vx, vy, radius, inv_th,
                    neighbors, count, px, py, dx, dy):
    """RVO2's obstacle ORCA lines of one agent (position ``a``, velocity ``v``) from its
    ``count`` obstacle ``neighbors`` (edge start vertices, nearest first), written to
    ``px, py, dx, dy`` from index 0; returns how many."""
    n = 0
    r_sq = radius * radius
    for k in range(count):
        o1 = neighbors[k]
        o2 = nxt[o1]
        r1x, r1y = vertex[o1, 0] - ax, vertex[o1, 1] - ay
        r2x, r2y = vertex[o2, 0] - ax, vertex[o2, 1] - ay
        covered = False
        for j in range(n):
            if (_det(inv_th * r1x - px[j], inv_th * r1y - py[j], dx[j], dy[j])
                    - inv_th * radius >= -RVO_EPSILON
                    and _det(inv_th * r2x - px[j], inv_th * r2y - py[j], dx[j], dy[j])
                    - inv_th * radius >= -RVO_EPSILON):
                covered = True
                break
        if covered:
            continue
        d1, d2 = r1x * r1x + r1y * r1y, r2x * r2x + r2y * r2y
        ox, oy = vertex[o2, 0] - vertex[o1, 0], vertex[o2, 1] - vertex[o1, 1]
        s = (-r1x * ox - r1y * oy) / (ox * ox + oy * oy)
        dlx, dly = -r1x - s * ox, -r1y - s * oy
        d_line = dlx * dlx + dly * dly
        if s < 0.0 and d1 <= r_sq:  # collision with the left vertex
            if convex[o1]:
                norm = math.sqrt(d1)
                px[n], py[n], dx[n], dy[n] = 0.0, 0.0, -r1y / norm, r1x / norm
                n += 1
            continue
        if s > 1.0 and d2 <= r_sq:  # collision with the right vertex
            if convex[o2] and _det(r2x, r2y, direction[o2, 0], direction[o2, 1]) >= 0.0:
                norm = math.sqrt(d2)
                px[n], py[n], dx[n], dy[n] = 0.0, 0.0, -r2y / norm, r2x / norm
                n += 1
            continue
        if s >= 0.0 and s < 1.0 and d_line <= r_sq:  # collision with the edge
            px[n], py[n], dx[n], dy[n] = 0.0, 0.0, -direction[o1, 0], -direction[o1, 1]
            n += 1
            continue
        if s < 0.0 and d_line <= r_sq:  # seen obliquely: the left vertex alone
            if not convex[o1]:
                continue
            o2 = o1
            llx, lly = _leg(r1x, r1y, d1, radius, True)
            rlx, rly = _leg(r1x, r1y, d1, radius, False)
        elif s > 1.0 and d_line <= r_sq:  # seen obliquely: the right vertex alone
            if not convex[o2]:
                continue
            o1 = o2
            llx, lly = _leg(r2x, r2y, d2, radius, True)
            rlx, rly = _leg(r2x, r2y, d2, radius, False)
        else:
            if convex[o1]:
                llx, lly = _leg(r1x, r1y, d1, radius, True)
            else:
                llx, lly = -direction[o1, 0], -direction[o1, 1]
            if convex[o2]:
                rlx, rly = _leg(r2x, r2y, d2, radius, False)
            else:
                rlx, rly = direction[o1, 0], direction[o1, 1]
        left_n = prv[o1]
        left_foreign = right_foreign = False
        if convex[o1] and _det(llx, lly, -direction[left_n, 0], -direction[left_n, 1]) >= 0.0:
            llx, lly = -direction[left_n, 0], -direction[left_n, 1]
            left_foreign = True
        if convex[o2] and _det(rlx, rly, direction[o2, 0], direction[o2, 1]) <= 0.0:
            rlx, rly = direction[o2, 0], direction[o2, 1]
            right_foreign = True
        lcx, lcy = inv_th * (vertex[o1, 0] - ax), inv_th * (vertex[o1, 1] - ay)
        rcx, rcy = inv_th * (vertex[o2, 0] - ax), inv_th * (vertex[o2, 1] - ay)
        cvx, cvy = rcx - lcx, rcy - lcy
        same = o1 == o2
        t = 0.5 if same else ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
        t_left = (vx - lcx) * llx + (vy - lcy) * lly
        t_right = (vx - rcx) * rlx + (vy - rcy) * rly
        left_circle = (t < 0.0 and t_left < 0.0) or (same and t_left < 0.0 and t_right < 0.0)
        if left_circle or (t > 1.0 and t_right < 0.0):  # project on a cut-off circle
            cx, cy = (lcx, lcy) if left_circle else (rcx, rcy)
            px[n], py[n], dx[n], dy[n] = _cutoff_line(vx, vy, cx, cy, radius * inv_th)
            n += 1
            continue
        d_cut = math.inf if (t < 0.0 or t > 1.0 or same) else \
            (vx - lcx - t * cvx) ** 2 + (vy - lcy - t * cvy) ** 2
        d_left = math.inf if t_left < 0.0 else \
            (vx - lcx - t_left * llx) ** 2 + (vy - lcy - t_left * lly) ** 2
        d_right = math.inf if t_right < 0.0 else \
            (vx - rcx - t_right * rlx) ** 2 + (vy - rcy - t_right * rly) ** 2
        if d_cut <= d_left and d_cut <= d_right:
            ldx, ldy, cx, cy = -direction[o1, 0], -direction[o1, 1], lcx, lcy
        elif d_left <= d_right:
            if left_foreign:
                continue
            ldx, ldy, cx, cy = llx, lly, lcx, lcy
        else:
            if right_foreign:
                continue
            ldx, ldy, cx, cy = -rlx, -rly, rcx, rcy
        dx[n], dy[n] = ldx, ldy
        px[n], py[n] = cx + radius * inv_th * -ldy, cy + radius * inv_th * ldx
        n += 1
    return n


@njit(cache=True)
def agent_velocity(p, v, radius, proxemic, awareness, pref, speed, i, neighbor_dist,
                   time_horizon, dt, vertex, nxt, prv, convex, direction, time_horizon_obst,
                   ob_v, n_ob, nb_d, nb_j, lines, scratch):
    """ORCA velocity of agent ``i`` of one environment (rows ``(N, ...)``) given its
    ``n_ob`` obstacle neighbours ``ob_v`` (nearest first); ``nb_d, nb_j``: ``max_neighbors``
    scratch, ``lines, scratch``: ``(4, max_neighbors + V)`` line buffers."""
    px, py, dx, dy = lines[0], lines[1], lines[2], lines[3]
    n_obst = _obstacle_lines(vertex, nxt, prv, convex, direction, p[i, 0], p[i, 1], v[i, 0],
                             v[i, 1], radius[i], 1.0 / time_horizon_obst, ob_v, n_ob, px, py,
                             dx, dy)
    to_robot = awareness[i]  # agent 0 (the robot, when it plans): its own share
    count = _nearest(p, i, neighbor_dist, nb_d, nb_j, to_robot <= 0.0)
    reach = radius[i] + proxemic[i]
    for n in range(count):
        j = nb_j[n]
        share, combined = 0.5 if i > 0 else to_robot, reach + radius[j]
        if j == 0:  # the robot: the human's share, and its zone scaled alike
            share = to_robot
            combined = radius[i] + proxemic[i] * (2.0 * to_robot) + radius[0]
        m = n_obst + n
        px[m], py[m], dx[m], dy[m] = _orca_line(
            p[i, 0], p[i, 1], v[i, 0], v[i, 1], p[j, 0], p[j, 1], v[j, 0], v[j, 1],
            combined, share, 1.0 / time_horizon, 1.0 / dt)
    total = n_obst + count
    fail, rx, ry = _lp2(px, py, dx, dy, total, speed, pref[i, 0], pref[i, 1], False)
    if fail < total:
        rx, ry = _lp3(px, py, dx, dy, total, n_obst, fail, speed, rx, ry, scratch[0],
                      scratch[1], scratch[2], scratch[3])
    return rx, ry


@njit(cache=True, parallel=True)
def orca_velocities(pos, vel, radius, proxemic, awareness, pref_vel, max_speed, first,
                    last, neighbor_dist, max_neighbors, time_horizon, dt, out, vertex, nxt, prv,
                    convex, direction, time_horizon_obst):
    """New ORCA velocities of agents ``first..last-1`` of every environment, written to ``out``.

    Args:
        pos, vel, pref_vel: ``(E, N, 2)`` positions, current and preferred velocities.
        radius, proxemic, max_speed: ``(E, N)`` body radius, proxemic radius, speed limit.
        awareness: ``(E, N)`` each human's share of the avoidance toward agent 0; column 0:
            agent 0's own share toward the humans.
        first, last: agents outside ``first..last-1`` are avoided, not moved (the humans'
            step: ``first=1, last=N``; the robot's planner: ``first=0, last=1``).
        out: ``(E, N, 2)``; only ``out[:, first:last]`` is written.
        vertex, nxt, prv, convex, direction: ``(E, V, ...)`` obstacle vertex records
            (:mod:`sinrl.sim.obstacles`; ``V = 0``: no obstacles); agents keep their body
            radius from them, looking ``time_horizon_obst`` seconds ahead.
    """
    n_env, n_agents = pos.shape[0], pos.shape[1]
    n_vert = vertex.shape[1]
    for e in prange(n_env):
        nb_d = np.empty(max_neighbors)
        nb_j = np.empty(max_neighbors, np.int64)
        ob_d = np.empty(n_vert)
        ob_v = np.empty(n_vert, np.int64)
        lines = np.empty((4, max_neighbors + n_vert))
        scratch = np.empty((4, max_neighbors + n_vert))
        for i in range(first, min(last, n_agents)):
            speed = max_speed[e, i]
            reach_sq = (time_horizon_obst * speed + radius[e, i]) ** 2
            n_ob = _obstacle_neighbors(vertex[e], nxt[e], pos[e, i, 0], pos[e, i, 1], reach_sq,
                                       ob_d, ob_v)
            rx, ry = agent_velocity(pos[e], vel[e], radius[e], proxemic[e], awareness[e],
                                    pref_vel[e], speed, i, neighbor_dist, time_horizon, dt,
                                    vertex[e], nxt[e], prv[e], convex[e], direction[e],
                                    time_horizon_obst, ob_v, n_ob, nb_d, nb_j, lines, scratch)
            out[e, i, 0] = rx
            out[e, i, 1] = ry


@njit(cache=True)
def wall_velocities(pos, vel, radius, wanted, max_speed, vertex, nxt, prv, convex, direction,
                    time_horizon_obst, out):
    """Agent 0's velocity nearest ``wanted`` that keeps its body off the obstacles for
    ``time_horizon_obst`` seconds (ORCA's obstacle lines alone, no agent), in every
    environment; a ``wanted`` that keeps off them is returned as it is.

    Args:
        pos, vel: ``(E, N, 2)`` positions and current velocities (row 0 is used).
        radius, max_speed: ``(E, N)`` (column 0).  wanted: ``(E, 2)``.
        out: ``(E, 2)``, written.
    """
    n_vert = vertex.shape[1]
    ob_d = np.empty(n_vert)
    ob_v = np.empty(n_vert, np.int64)
    lines = np.empty((4, n_vert))
    scratch = np.empty((4, n_vert))
    for e in range(pos.shape[0]):
        speed = max_speed[e, 0]
        reach_sq = (time_horizon_obst * speed + radius[e, 0]) ** 2
        n_ob = _obstacle_neighbors(vertex[e], nxt[e], pos[e, 0, 0], pos[e, 0, 1], reach_sq,
                                   ob_d, ob_v)
        px, py, dx, dy = lines[0], lines[1], lines[2], lines[3]
        total = _obstacle_lines(vertex[e], nxt[e], prv[e], convex[e], direction[e],
                                pos[e, 0, 0], pos[e, 0, 1], vel[e, 0, 0], vel[e, 0, 1],
                                radius[e, 0], 1.0 / time_horizon_obst, ob_v, n_ob, px, py, dx,
                                dy)
        fail, rx, ry = _lp2(px, py, dx, dy, total, speed, wanted[e, 0], wanted[e, 1], False)
        if fail < total:
            rx, ry = _lp3(px, py, dx, dy, total, total, fail, speed, rx, ry, scratch[0],
                          scratch[1], scratch[2], scratch[3])
        out[e, 0] = rx
        out[e, 1] = ry
