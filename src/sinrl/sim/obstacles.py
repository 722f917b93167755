"""Static obstacles: polygons in RVO2's convention, packed into batched arrays.

A polygon is a ``(k, 2)`` vertex array. As in RVO2's ``addObstacle``, a solid obstacle lists
its vertices counter-clockwise, and ``k = 2`` is a thin wall (a segment) that is solid from
both sides. Vertex ``v`` starts the edge ``v -> next[v]``; per vertex RVO2 keeps the unit
direction of that edge and whether the vertex is convex (``left_of(prev, v, next) >= 0``,
always true for a segment's two ends). The simulator holds every environment's obstacles as
``(E, V, ...)`` arrays padded to the scenario's vertex count (``next = -1`` marks a padding
vertex), so an obstacle-free scenario has ``V = 0`` and every loop over obstacles is empty.

Written by hand (numba) for the same reason as :mod:`sinrl.sim.orca`: RVO2 builds its
obstacle kd-tree per simulator in C++, one scene at a time; here every scene of the batch is
queried in compiled code. The geometry (nearest points, swept contact) is shared by the human
motion models, the robot's collision check and the observation
(``docs/decisions.md``, Obstacles).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit


def as_polygon(vertices) -> np.ndarray:
    """``(k, 2)`` float64 vertices of one obstacle; ``ValueError`` unless ``k >= 2``, finite,
    and no two consecutive vertices equal."""
    poly = np.asarray(vertices, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 2:
        raise ValueError(f"an obstacle needs (k >= 2, 2) vertices, got shape {poly.shape}")
    if not np.all(np.isfinite(poly)):
        raise ValueError("obstacle vertices must be finite")
    step = np.roll(poly, -1, axis=0) - poly
    if np.any(np.hypot(step[:, 0], step[:, 1]) < 1e-9):
        raise ValueError("an obstacle has two equal consecutive vertices")
    return poly


def vertex_count(polygons: Sequence[np.ndarray]) -> int:
    """Number of vertices of ``polygons`` (the ``V`` they take in the state)."""
    return sum(len(p) for p in polygons)


@dataclass
class PackedObstacles:
    """One environment's obstacles as RVO2 vertex records, padded to ``V`` vertices.

    Attributes:
        vertex: ``(V, 2)`` positions.
        next, prev: ``(V,)`` int64 neighbouring vertices of the same polygon (-1: padding).
        convex: ``(V,)`` RVO2's convexity flag.
        direction: ``(V, 2)`` unit direction of the edge that starts at each vertex.
        polygon: ``(V,)`` index of the polygon each vertex belongs to (-1: padding).
    """

    vertex: np.ndarray
    next: np.ndarray
    prev: np.ndarray
    convex: np.ndarray
    direction: np.ndarray
    polygon: np.ndarray


def pack(polygons: Sequence[np.ndarray], capacity: int) -> PackedObstacles:
    """RVO2's vertex records of ``polygons`` padded to ``capacity`` vertices."""
    need = vertex_count(polygons)
    if need > capacity:
        raise ValueError(f"{need} obstacle vertices do not fit the state's {capacity}")
    out = PackedObstacles(np.zeros((capacity, 2)), np.full(capacity, -1, np.int64),
                          np.full(capacity, -1, np.int64), np.zeros(capacity, np.bool_),
                          np.zeros((capacity, 2)), np.full(capacity, -1, np.int64))
    base = 0
    for p_id, poly in enumerate(polygons):
        k = len(poly)
        idx = base + np.arange(k)
        nxt, prv = np.roll(idx, -1), np.roll(idx, 1)
        out.vertex[idx] = poly
        out.next[idx], out.prev[idx], out.polygon[idx] = nxt, prv, p_id
        edge = poly[np.roll(np.arange(k), -1)] - poly
        out.direction[idx] = edge / np.hypot(edge[:, 0], edge[:, 1])[:, None]
        if k == 2:
            out.convex[idx] = True
        else:
            a, b, c = poly[np.roll(np.arange(k), 1)], poly, poly[np.roll(np.arange(k), -1)]
            out.convex[idx] = _left_of_arrays(a, b, c) >= 0.0
        base += k
    return out


def _left_of_arrays(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    return (a[:, 0] - c[:, 0]) * (b[:, 1] - a[:, 1]) - (a[:, 1] - c[:, 1]) * (b[:, 0] - a[:, 0])


@njit(cache=True, inline="always")
def left_of(ax, ay, bx, by, cx, cy):
    """RVO2's ``leftOf``: > 0 when ``c`` lies left of the line ``a -> b``."""
    return (ax - cx) * (by - ay) - (ay - cy) * (bx - ax)


@njit(cache=True, inline="always")
def closest_on_segment(ax, ay, bx, by, px, py):
    """The point of segment ``a b`` nearest to ``p``."""
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    t = 0.0
    if ee > 0.0:
        t = min(max(((px - ax) * ex + (py - ay) * ey) / ee, 0.0), 1.0)
    return ax + t * ex, ay + t * ey


@njit(cache=True, inline="always")
def dist_sq_point_segment(ax, ay, bx, by, px, py):
    """Squared distance from ``p`` to segment ``a b`` (RVO2's ``distSqPointLineSegment``)."""
    qx, qy = closest_on_segment(ax, ay, bx, by, px, py)
    return (px - qx) ** 2 + (py - qy) ** 2


@njit(cache=True)
def _cross_segments(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether the segments ``a b`` and ``c d`` intersect (touching counts)."""
    d1 = left_of(cx, cy, dx, dy, ax, ay)
    d2 = left_of(cx, cy, dx, dy, bx, by)
    d3 = left_of(ax, ay, bx, by, cx, cy)
    d4 = left_of(ax, ay, bx, by, dx, dy)
    return ((d1 > 0.0) != (d2 > 0.0) or d1 == 0.0 or d2 == 0.0) and \
        ((d3 > 0.0) != (d4 > 0.0) or d3 == 0.0 or d4 == 0.0)


@njit(cache=True)
def segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    """Smallest distance between the segments ``a b`` and ``c d``."""
    if _cross_segments(ax, ay, bx, by, cx, cy, dx, dy):
        return 0.0
    best = dist_sq_point_segment(cx, cy, dx, dy, ax, ay)
    best = min(best, dist_sq_point_segment(cx, cy, dx, dy, bx, by))
    best = min(best, dist_sq_point_segment(ax, ay, bx, by, cx, cy))
    best = min(best, dist_sq_point_segment(ax, ay, bx, by, dx, dy))
    return math.sqrt(best)


@njit(cache=True)
def swept_wall_distance(vertex, nxt, x0, y0, x1, y1):
    """Smallest distance from the straight motion ``(x0, y0) -> (x1, y1)`` to any obstacle
    edge of one environment (``inf`` without obstacles)."""
    best = math.inf
    for v in range(vertex.shape[0]):
        w = nxt[v]
        if w < 0:
            continue
        d = segment_distance(x0, y0, x1, y1, vertex[v, 0], vertex[v, 1], vertex[w, 0],
                             vertex[w, 1])
        best = min(best, d)
    return best


@njit(cache=True)
def wall_hits(vertex, nxt, start, after, radius, out):
    """``out (E, A)``: whether the straight move from ``start (E, 2)`` to each of ``after
    (E, A, 2)`` comes within ``radius (E,)`` of an obstacle edge."""
    for e in range(after.shape[0]):
        for k in range(after.shape[1]):
            out[e, k] = swept_wall_distance(vertex[e], nxt[e], start[e, 0], start[e, 1],
                                            after[e, k, 0], after[e, k, 1]) <= radius[e]


@njit(cache=True)
def nearest_points(pos, vertex, nxt, polygon, n_polygons, out):
    """``out (E, P, 3)``: per environment and polygon, the boundary point nearest to
    ``pos (E, 2)`` and its distance (``inf`` for polygons the environment lacks)."""
    for e in range(pos.shape[0]):
        for p in range(n_polygons):
            out[e, p, 0] = 0.0
            out[e, p, 1] = 0.0
            out[e, p, 2] = math.inf
        px, py = pos[e, 0], pos[e, 1]
        for v in range(vertex.shape[1]):
            w = nxt[e, v]
            if w < 0:
                continue
            qx, qy = closest_on_segment(vertex[e, v, 0], vertex[e, v, 1], vertex[e, w, 0],
                                        vertex[e, w, 1], px, py)
            d = math.sqrt((px - qx) ** 2 + (py - qy) ** 2)
            p = polygon[e, v]
            if d < out[e, p, 2]:
                out[e, p, 0], out[e, p, 1], out[e, p, 2] = qx, qy, d


def point_in_polygon(point: np.ndarray, poly: np.ndarray) -> bool:
    """Whether ``point`` lies strictly inside the closed polygon ``poly`` (even-odd rule; a
    segment has no inside)."""
    if len(poly) < 3:
        return False
    x, y = point
    inside = False
    for (ax, ay), (bx, by) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside


def clearance(point: np.ndarray, polygons: Sequence[np.ndarray]) -> float:
    """Distance from ``point`` to the nearest obstacle boundary, negative inside one
    (``inf`` without obstacles)."""
    best = math.inf
    for poly in polygons:
        for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
            best = min(best, math.sqrt(dist_sq_point_segment(a[0], a[1], b[0], b[1],
                                                             point[0], point[1])))
        if point_in_polygon(point, poly):
            return -best
    return best
