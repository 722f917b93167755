"""Batched social force model (Helbing & Molnár 1995, circular repulsion;
``docs/decisions.md``, Simulation).

Hand-written in numba for the same reason as :mod:`sinrl.sim.orca`: the maintained
implementations (e.g. PySocialForce) step one scene at a time in Python. Each human ``i`` is
driven toward its preferred velocity and repelled by every agent ``j`` within
``neighbor_dist`` with ``A exp((r_ij - d_ij) / B)``, ``r_ij = r_i + r_prox_i + r_j``, weighted
by an anisotropy factor that favours agents ahead. The force is integrated with explicit Euler
over ``dt`` and the speed clipped to ``v_pref``. The robot's (agent 0's) repulsion on human
``i`` is scaled by ``awareness[e, i] / 0.5`` (:mod:`sinrl.sim.awareness`; 0: the human does
not see the robot); when the robot plans with the model (``first=0``), every human's force on
it is scaled by ``awareness[e, 0] / 0.5``, its own share. Each obstacle polygon within
``neighbor_dist`` repels with ``A_w exp((r_i - d_iw) / B_w)`` from its nearest boundary point
(Helbing's wall force, one per polygon).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sinrl.sim.obstacles import closest_on_segment


@njit(cache=True, parallel=True)
def sfm_velocities(pos, vel, radius, proxemic, awareness, pref_vel, max_speed, first, last, tau,
                   strength, force_range, anisotropy, neighbor_dist, dt, out, vertex, nxt,
                   polygon, n_polygons, wall_strength, wall_range):
    """New social-force velocities of agents ``first..last-1``, written to ``out`` ``(E, N, 2)``.

    Shapes as in :func:`sinrl.sim.orca.orca_velocities`; ``vertex, nxt, polygon`` the
    obstacle vertex records (``(E, V, ...)``) of ``n_polygons`` polygons at most.
    """
    n_env, n_agents = pos.shape[0], pos.shape[1]
    for e in prange(n_env):
        best = np.empty((n_polygons, 3))
        for i in range(first, min(last, n_agents)):
            fx = (pref_vel[e, i, 0] - vel[e, i, 0]) / tau
            fy = (pref_vel[e, i, 1] - vel[e, i, 1]) / tau
            hx, hy = pref_vel[e, i, 0], pref_vel[e, i, 1]
            h_norm = math.sqrt(hx * hx + hy * hy)
            reach = radius[e, i] + proxemic[e, i]
            for j in range(n_agents):
                scale = 2.0 * awareness[e, i] if i == 0 or j == 0 else 1.0
                if j == i or scale <= 0.0:
                    continue
                ddx = pos[e, i, 0] - pos[e, j, 0]
                ddy = pos[e, i, 1] - pos[e, j, 1]
                dist = math.sqrt(ddx * ddx + ddy * ddy)
                if dist >= neighbor_dist or dist < 1e-9:
                    continue
                nx, ny = ddx / dist, ddy / dist
                weight = 1.0
                if h_norm > 1e-9:
                    cos_phi = -(nx * hx + ny * hy) / h_norm
                    weight = anisotropy + (1.0 - anisotropy) * 0.5 * (1.0 + cos_phi)
                mag = strength * math.exp((reach + radius[e, j] - dist) / force_range) * weight
                mag *= scale
                fx += mag * nx
                fy += mag * ny
            wx, wy = _wall_force(pos[e, i, 0], pos[e, i, 1], radius[e, i], vertex[e], nxt[e],
                                 polygon[e], best, wall_strength, wall_range, neighbor_dist)
            fx += wx
            fy += wy
            vx = vel[e, i, 0] + fx * dt
            vy = vel[e, i, 1] + fy * dt
            speed = math.sqrt(vx * vx + vy * vy)
            if speed > max_speed[e, i]:
                vx *= max_speed[e, i] / speed
                vy *= max_speed[e, i] / speed
            out[e, i, 0] = vx
            out[e, i, 1] = vy


@njit(cache=True)
def _wall_force(x, y, r, vertex, nxt, polygon, best, wall_strength, wall_range, reach):
    """Sum over polygons of ``A_w exp((r - d) / B_w)`` away from each nearest boundary
    point within ``reach`` (``best``: ``(P, 3)`` scratch)."""
    best[:, 2] = math.inf
    for v in range(vertex.shape[0]):
        w = nxt[v]
        if w < 0:
            continue
        qx, qy = closest_on_segment(vertex[v, 0], vertex[v, 1], vertex[w, 0], vertex[w, 1], x, y)
        d = math.sqrt((x - qx) ** 2 + (y - qy) ** 2)
        p = polygon[v]
        if d < best[p, 2]:
            best[p, 0], best[p, 1], best[p, 2] = qx, qy, d
    fx, fy = 0.0, 0.0
    for p in range(best.shape[0]):
        d = best[p, 2]
        if d >= reach or d < 1e-9:
            continue
        mag = wall_strength * math.exp((r - d) / wall_range)
        fx += mag * (x - best[p, 0]) / d
        fy += mag * (y - best[p, 1]) / d
    return fx, fy
