"""Routes around static obstacles: every agent's shortest path through the obstacles,
followed waypoint by waypoint (``docs/decisions.md``, Obstacles).

ORCA and the social force are local: an agent whose goal lies behind a wall slides along the
wall and never finds the door. As in crowd simulators that pair a local model with a global
planner (Menge, PedSim, CrowdNav's successors), each agent gets a route when its goal is set:
the shortest path of a visibility graph whose nodes are the obstacles' convex corners pushed
``margin`` outward (a wall's two tips get three nodes each, ahead and to either side), its
edges the straight lines that cross no obstacle edge. The agent heads for the first waypoint
of its route and moves on to the next as soon as it sees it (the string pulled tight), so a
route costs one visibility test per agent and step. Without obstacles the route is the goal
itself and nothing changes.

Written by hand because the maintained planners (OMPL, pyvisgraph) plan one query at a time
in Python or C++ without numba, and the graph here has tens of nodes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit, prange

from sinrl.sim.obstacles import segment_distance

#: how far outside an obstacle's corner a route's waypoint lies (metres): more than a body
#: radius (0.3 m), so that following the route keeps the body clear of the corner
MARGIN = 0.5
#: how far a route's legs stay from every obstacle edge (a body radius): a leg that grazes a
#: wall's tip would have the agent's body slide onto the wall's far side
CLEARANCE = 0.3
#: waypoints a route keeps (the goal included; a longer path keeps its first ones)
ROUTE_POINTS = 6


def route_nodes(polygons: Sequence[np.ndarray], margin: float = MARGIN) -> np.ndarray:
    """``(K, 2)`` candidate waypoints: every convex corner of a counter-clockwise polygon
    pushed ``margin`` out along its edges' normals, and around each tip of a thin wall the
    points ``margin`` ahead of it and to either side of it."""
    nodes = []
    for poly in polygons:
        k = len(poly)
        if k == 2:
            for tip, other in ((poly[0], poly[1]), (poly[1], poly[0])):
                ahead = (tip - other) / np.linalg.norm(tip - other)
                side = np.array([-ahead[1], ahead[0]])
                nodes += [tip + margin * ahead, tip + margin * (ahead + side),
                          tip + margin * (ahead - side)]
            continue
        for i in range(k):
            a, b, c = poly[i - 1], poly[i], poly[(i + 1) % k]
            if (a[0] - c[0]) * (b[1] - a[1]) - (a[1] - c[1]) * (b[0] - a[0]) < 0.0:
                continue  # a reflex corner: no shortest path bends there
            n1 = _outward(b - a)
            n2 = _outward(c - b)
            nodes.append(b + margin * (n1 + n2))
    return np.array(nodes, dtype=np.float64).reshape(-1, 2)


def _outward(edge: np.ndarray) -> np.ndarray:
    """Unit normal to the right of ``edge`` (outward for a counter-clockwise polygon)."""
    return np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)


@njit(cache=True)
def visible(ax, ay, bx, by, vertex, nxt, clearance=0.0):
    """Whether the straight line ``a b`` passes more than ``clearance`` from every obstacle
    edge (``(V, 2)`` records; 0: crosses none)."""
    for v in range(vertex.shape[0]):
        w = nxt[v]
        if w >= 0 and segment_distance(ax, ay, bx, by, vertex[v, 0], vertex[v, 1],
                                       vertex[w, 0], vertex[w, 1]) <= clearance + 1e-9:
            return False
    return True


def _edges(points: np.ndarray, vertex: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """``(P, P)`` visibility lengths between ``points`` (``inf``: blocked, 0 on the diagonal)."""
    p = len(points)
    out = np.full((p, p), np.inf)
    np.fill_diagonal(out, 0.0)
    for i in range(p):
        for j in range(i + 1, p):
            if visible(points[i, 0], points[i, 1], points[j, 0], points[j, 1], vertex, nxt,
                       CLEARANCE):
                out[i, j] = out[j, i] = float(np.hypot(*(points[i] - points[j])))
    return out


class RouteGraph:
    """The visibility graph of one obstacle set with its all-pairs shortest paths.

    Attributes:
        nodes: ``(K, 2)`` waypoints (:func:`route_nodes`).
        dist: ``(K, K)`` shortest route lengths between nodes (``inf``: none).
        hop: ``(K, K)`` int64 the node after ``i`` on the shortest route ``i -> j``.
    """

    def __init__(self, polygons: Sequence[np.ndarray], vertex: np.ndarray, nxt: np.ndarray,
                 margin: float = MARGIN) -> None:
        self.nodes = route_nodes(polygons, margin)
        dist = _edges(self.nodes, vertex, nxt)
        k = len(self.nodes)
        hop = np.tile(np.arange(k), (k, 1))
        for m in range(k):  # Floyd-Warshall
            through = dist[:, m:m + 1] + dist[m:m + 1, :]
            better = through < dist
            dist = np.where(better, through, dist)
            hop = np.where(better, hop[:, m:m + 1], hop)
        self.dist, self.hop = dist, hop.astype(np.int64)


_GRAPHS: dict[bytes, RouteGraph] = {}


def polygons_of(vertex: np.ndarray, nxt: np.ndarray) -> list[np.ndarray]:
    """The polygons of one environment's vertex records (``(V, 2)``, ``(V,)``)."""
    polygons, seen = [], set()
    for v in np.flatnonzero(nxt >= 0).tolist():
        if v in seen:
            continue
        ring = [v]
        while nxt[ring[-1]] != v:
            ring.append(int(nxt[ring[-1]]))
        seen.update(ring)
        polygons.append(vertex[ring])
    return polygons


def route_graph(vertex: np.ndarray, nxt: np.ndarray) -> RouteGraph:
    """The :class:`RouteGraph` of one environment's obstacle records (built once per
    obstacle set and process)."""
    key = np.ascontiguousarray(vertex).tobytes() + np.ascontiguousarray(nxt).tobytes()
    if key not in _GRAPHS:
        _GRAPHS[key] = RouteGraph(polygons_of(vertex, nxt), vertex, nxt)
    return _GRAPHS[key]


@njit(cache=True)
def plan_routes(start, goal, nodes, dist, hop, vertex, nxt, out):
    """Every agent's route ``out (n, R, 2)`` from ``start`` to ``goal`` ``(n, 2)``: the
    waypoints of its shortest path, then its goal repeated to fill the ``R`` points (a path
    of more waypoints keeps its first ``R - 1``); returns the ``(n,)`` route lengths."""
    n, r = start.shape[0], out.shape[1]
    k = nodes.shape[0]
    lengths = np.empty(n)
    for a in range(n):
        sx, sy, gx, gy = start[a, 0], start[a, 1], goal[a, 0], goal[a, 1]
        for m in range(r):
            out[a, m, 0], out[a, m, 1] = gx, gy
        lengths[a] = math.sqrt((gx - sx) ** 2 + (gy - sy) ** 2)
        if visible(sx, sy, gx, gy, vertex, nxt, CLEARANCE):
            continue
        from_start = np.full(k, np.inf)
        to_goal = np.full(k, np.inf)
        for i in range(k):
            if visible(sx, sy, nodes[i, 0], nodes[i, 1], vertex, nxt, CLEARANCE):
                from_start[i] = math.sqrt((nodes[i, 0] - sx) ** 2 + (nodes[i, 1] - sy) ** 2)
            if visible(nodes[i, 0], nodes[i, 1], gx, gy, vertex, nxt, CLEARANCE):
                to_goal[i] = math.sqrt((nodes[i, 0] - gx) ** 2 + (nodes[i, 1] - gy) ** 2)
        best, bi, bj = math.inf, -1, -1
        for i in range(k):
            if not math.isfinite(from_start[i]):
                continue
            for j in range(k):
                total = from_start[i] + dist[i, j] + to_goal[j]
                if total < best:
                    best, bi, bj = total, i, j
        if bi < 0:
            continue  # no route: head straight for the goal
        lengths[a] = best
        m, i = 0, bi
        while m < r - 1:
            out[a, m, 0], out[a, m, 1] = nodes[i, 0], nodes[i, 1]
            m += 1
            if i == bj:
                break
            i = hop[i, bj]
    return lengths


@njit(cache=True, parallel=True)
def advance_routes(pos, route, index, vertex, nxt, radius, lost):
    """Move every agent's route ``index`` ``(E, N)`` on while its next waypoint (of ``route``
    ``(E, N, K, 2)``) is in sight from its position ``(E, N, 2)`` with its body (``radius``
    ``(E, N)``) clear of every obstacle on the way; ``lost (E, N)``: whether an agent's
    waypoint is then behind a wall (pushed off its route: it needs a new one)."""
    for e in prange(pos.shape[0]):
        for i in range(pos.shape[1]):
            while index[e, i] + 1 < route.shape[2]:
                k = index[e, i] + 1
                if not visible(pos[e, i, 0], pos[e, i, 1], route[e, i, k, 0],
                               route[e, i, k, 1], vertex[e], nxt[e], radius[e, i]):
                    break
                index[e, i] = k
            k = index[e, i]
            lost[e, i] = not visible(pos[e, i, 0], pos[e, i, 1], route[e, i, k, 0],
                                     route[e, i, k, 1], vertex[e], nxt[e])
