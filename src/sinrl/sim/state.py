"""The batched simulator state: a struct of arrays over ``(env, agent)``.

``E`` environments, ``N`` agents each; agent 0 is the robot, agents ``1..N-1`` are humans.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from sinrl.sim.awareness import RECIPROCAL
from sinrl.sim.obstacles import PackedObstacles, pack
from sinrl.sim.routes import ROUTE_POINTS, plan_routes, route_graph
from sinrl.sim.scenarios import Layout

_PACKED: dict[tuple[bytes, int], PackedObstacles] = {}


def packed_obstacles(polygons: tuple[np.ndarray, ...], capacity: int) -> PackedObstacles:
    """:func:`~sinrl.sim.obstacles.pack` of ``polygons``, made once per obstacle set (a
    scenario's obstacles are the same at every reset)."""
    if not polygons:
        return pack(polygons, capacity)
    key = (b"|".join(np.ascontiguousarray(p).tobytes() for p in polygons), capacity)
    if key not in _PACKED:
        if len(_PACKED) > 256:
            _PACKED.clear()
        _PACKED[key] = pack(polygons, capacity)
    return _PACKED[key]


#: fields that are replaced at reset and never written in place, so :meth:`CrowdState.copy`
#: shares them (a recorded episode's tracks are megabytes; the obstacles are static):
#: the simulator step copies only what it writes
SHARED = ("track", "obstacle_vertex", "obstacle_next", "obstacle_prev", "obstacle_convex",
          "obstacle_direction", "obstacle_polygon", "obstacle_used")


@dataclass
class CrowdState:
    """State of ``E`` environments with ``N`` agents (robot at index 0).

    Attributes:
        pos, vel, goal: ``(E, N, 2)`` positions, velocities (m/s) and goals.
        radius, proxemic, v_pref: ``(E, N)`` body radius, proxemic radius (0 for the robot),
            preferred speed.
        awareness: ``(E, N)`` each human's share of the avoidance toward the robot
            (:mod:`sinrl.sim.awareness`; hidden from the robot; 0.5 at index 0, unused).
        present: ``(E, N)`` whether each agent takes part in the episode; absent humans are
            parked out of reach (:class:`~sinrl.sim.config.VariationConfig`) and the
            observation leaves them out (the robot, index 0, is always present).
        heading: ``(E,)`` robot heading in ``[-pi, pi)``.
        steps: ``(E,)`` steps taken in the current episode.
        start_dist: ``(E,)`` straight-line start-goal distance of the robot.
        path_length: ``(E,)`` distance the robot travelled.
        min_gap: ``(E,)`` smallest body-edge distance robot-human seen (swept).
        pv_count: ``(E,)`` proxemic-violation entries (docs/decisions.md, Evaluation).
        inside: ``(E, N)`` whether the robot is inside human ``i``'s proxemic zone.
        speed_dev_sum, speed_dev_n: ``(E,)`` sum and count of ``| |v_i| - v_pref_i |`` over
            humans within the interaction radius (not yet at their goal), per step.
        human_overlaps: ``(E,)`` human-human body overlaps (pair-steps).
        obstacle_vertex, obstacle_next, obstacle_prev, obstacle_convex, obstacle_direction,
        obstacle_polygon: ``(E, V, ...)`` every environment's static obstacles as RVO2
            vertex records (:class:`sinrl.sim.obstacles.PackedObstacles`), ``V = 0`` in an
            obstacle-free scenario.
        obstacle_used: ``(E, P)`` which of the ``P`` polygon slots each environment fills.
        route, route_index: ``(E, N, R, 2)`` every agent's route around the obstacles (its
            waypoints, then its goal repeated; :mod:`sinrl.sim.routes`) and ``(E, N)`` the
            waypoint it heads for; ``R = 0`` without obstacles (agents head for their goal).
        track: ``(E, N, S + 1, 2)`` each agent's recorded positions at the episode's steps
            (NaN: not in the scene; :mod:`sinrl.sim.recorded`), ``S + 1 = 0`` outside the
            recorded scenes. Set at reset and never written afterwards, so copies share it.
        reacting: ``(E, N)`` recorded humans that left their recording to avoid the robot
            (the ``replay_reactive`` model).
    """

    pos: np.ndarray
    vel: np.ndarray
    goal: np.ndarray
    radius: np.ndarray
    proxemic: np.ndarray
    v_pref: np.ndarray
    awareness: np.ndarray
    present: np.ndarray
    heading: np.ndarray
    steps: np.ndarray
    start_dist: np.ndarray
    path_length: np.ndarray
    min_gap: np.ndarray
    pv_count: np.ndarray
    inside: np.ndarray
    speed_dev_sum: np.ndarray
    speed_dev_n: np.ndarray
    human_overlaps: np.ndarray
    obstacle_vertex: np.ndarray
    obstacle_next: np.ndarray
    obstacle_prev: np.ndarray
    obstacle_convex: np.ndarray
    obstacle_direction: np.ndarray
    obstacle_polygon: np.ndarray
    obstacle_used: np.ndarray
    route: np.ndarray
    route_index: np.ndarray
    track: np.ndarray
    reacting: np.ndarray

    @classmethod
    def zeros(cls, n_envs: int, n_agents: int, n_vertices: int = 0,
              n_polygons: int = 0, n_track: int = 0) -> CrowdState:
        """An all-zero state of ``n_envs`` environments with ``n_agents`` agents and room for
        ``n_vertices`` obstacle vertices in ``n_polygons`` polygons each (all padding; with
        obstacles every agent gets a route of :data:`~sinrl.sim.routes.ROUTE_POINTS`)."""
        r = ROUTE_POINTS if n_vertices else 0
        e, n, v = n_envs, n_agents, n_vertices
        return cls(
            pos=np.zeros((e, n, 2)), vel=np.zeros((e, n, 2)), goal=np.zeros((e, n, 2)),
            radius=np.zeros((e, n)), proxemic=np.zeros((e, n)), v_pref=np.ones((e, n)),
            awareness=np.full((e, n), RECIPROCAL), present=np.ones((e, n), np.bool_),
            heading=np.zeros(e),
            steps=np.zeros(e, np.int64), start_dist=np.ones(e), path_length=np.zeros(e),
            min_gap=np.full(e, np.inf), pv_count=np.zeros(e, np.int64),
            inside=np.zeros((e, n), np.bool_), speed_dev_sum=np.zeros(e),
            speed_dev_n=np.zeros(e, np.int64), human_overlaps=np.zeros(e, np.int64),
            obstacle_vertex=np.zeros((e, v, 2)), obstacle_next=np.full((e, v), -1, np.int64),
            obstacle_prev=np.full((e, v), -1, np.int64),
            obstacle_convex=np.zeros((e, v), np.bool_), obstacle_direction=np.zeros((e, v, 2)),
            obstacle_polygon=np.full((e, v), -1, np.int64),
            obstacle_used=np.zeros((e, n_polygons), np.bool_),
            route=np.zeros((e, n, r, 2)), route_index=np.zeros((e, n), np.int64),
            track=np.zeros((e, n, n_track, 2)), reacting=np.zeros((e, n), np.bool_))

    @property
    def n_envs(self) -> int:
        return self.pos.shape[0]

    @property
    def n_agents(self) -> int:
        return self.pos.shape[1]

    @property
    def n_polygons(self) -> int:
        """The obstacle polygons one environment may hold (``P``)."""
        return self.obstacle_used.shape[1]

    def copy(self) -> CrowdState:
        """A copy whose arrays are the state's own (every array copied but the
        :data:`SHARED` ones, which no one writes in place)."""
        return CrowdState(**{f.name: getattr(self, f.name) if f.name in SHARED
                             else getattr(self, f.name).copy() for f in fields(self)})

    def subset(self, envs: np.ndarray) -> CrowdState:
        """The state of environments ``envs`` ``(K,)`` alone (a copy with ``E = K``)."""
        return CrowdState(**{f.name: getattr(self, f.name)[envs] for f in fields(self)})

    def place(self, envs: np.ndarray, layouts: list[Layout], radius: float) -> None:
        """Start new episodes in environments ``envs`` from ``layouts`` (in place)."""
        start = np.stack([lay.start for lay in layouts])
        goal = np.stack([lay.goal for lay in layouts])
        self.pos[envs] = start
        self.vel[envs] = 0.0
        self.goal[envs] = goal
        self.radius[envs] = radius
        self.proxemic[envs] = np.stack([lay.proxemic for lay in layouts])
        self.v_pref[envs] = np.stack([lay.v_pref for lay in layouts])
        self.awareness[envs] = np.stack([lay.awareness for lay in layouts])
        self.present[envs] = np.stack([lay.present for lay in layouts])
        to_goal = goal[:, 0] - start[:, 0]
        self.heading[envs] = [lay.heading for lay in layouts]
        self.start_dist[envs] = np.maximum(np.hypot(to_goal[:, 0], to_goal[:, 1]), 1e-9)
        self.min_gap[envs] = np.inf
        self.reacting[envs] = False
        if self.track.shape[2]:
            self._replace_rows("track", envs, [lay.track for lay in layouts])
        if self.obstacle_vertex.shape[1]:
            self._place_obstacles(envs, layouts)
        for arr in (self.steps, self.path_length, self.pv_count, self.inside,
                    self.speed_dev_sum, self.speed_dev_n, self.human_overlaps):
            arr[envs] = 0

    def _replace_rows(self, name: str, envs: np.ndarray, rows: list[np.ndarray]) -> None:
        """Rows ``envs`` of the :data:`SHARED` field ``name`` set in a new array (copies of
        the state made before keep theirs)."""
        arr = getattr(self, name).copy()
        arr[envs] = np.stack(rows)
        setattr(self, name, arr)

    def _place_obstacles(self, envs: np.ndarray, layouts: list[Layout]) -> None:
        """The layouts' obstacles and every agent's route around them."""
        capacity = self.obstacle_vertex.shape[1]
        for lay in layouts:
            if len(lay.obstacles) > self.n_polygons:
                raise ValueError(f"{len(lay.obstacles)} obstacles do not fit the state's "
                                 f"{self.n_polygons}")
        packed = [packed_obstacles(lay.obstacles, capacity) for lay in layouts]
        for name in ("vertex", "next", "prev", "convex", "direction", "polygon"):
            self._replace_rows(f"obstacle_{name}", envs, [getattr(p, name) for p in packed])
        self._replace_rows("obstacle_used", envs, [np.arange(self.n_polygons) <
                                                   len(lay.obstacles) for lay in layouts])
        for e in np.asarray(envs).tolist():
            self.start_dist[e] = max(self.plan(e, np.arange(self.n_agents))[0], 1e-9)

    def plan(self, e: int, agents: np.ndarray) -> np.ndarray:
        """New routes of ``agents`` of env ``e`` from where they stand to their goals around
        env ``e``'s obstacles; returns their ``(len(agents),)`` lengths."""
        graph = route_graph(self.obstacle_vertex[e], self.obstacle_next[e])
        route = np.empty((len(agents), self.route.shape[2], 2))
        lengths = plan_routes(self.pos[e, agents], self.goal[e, agents], graph.nodes,
                              graph.dist, graph.hop, self.obstacle_vertex[e],
                              self.obstacle_next[e], route)
        self.route[e, agents] = route
        self.route_index[e, agents] = 0
        return lengths

    def targets(self) -> np.ndarray:
        """``(E, N, 2)`` where each agent heads now: its route's waypoint, or its goal."""
        if self.route.shape[2] == 0:
            return self.goal
        return np.take_along_axis(self.route, self.route_index[..., None, None], axis=2)[:, :, 0]

    def goal_distance(self) -> np.ndarray:
        """``(E,)`` robot-goal distance."""
        d = self.goal[:, 0] - self.pos[:, 0]
        return np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
