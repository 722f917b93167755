"""Routes around obstacles: shortest paths of the visibility graph, followed in the step."""

import numpy as np

from sinrl.sim import CrowdSim, SimConfig
from sinrl.sim.obstacles import pack
from sinrl.sim.routes import plan_routes, route_graph, route_nodes, visible
from sinrl.sim.scenarios import doorway_walls, room_walls


def plan(polygons, start, goal, points=6):
    packed = pack(polygons, sum(len(p) for p in polygons))
    graph = route_graph(packed.vertex, packed.next)
    out = np.empty((len(start), points, 2))
    lengths = plan_routes(np.asarray(start, float), np.asarray(goal, float), graph.nodes,
                          graph.dist, graph.hop, packed.vertex, packed.next, out)
    return out, lengths, packed


def test_a_goal_in_sight_is_the_whole_route():
    route, length, _ = plan(room_walls(SimConfig(scenario="room")), [[-4.0, 0.0]], [[4.0, 0.0]])
    np.testing.assert_allclose(route[0], np.tile([4.0, 0.0], (6, 1)))
    assert length[0] == 8.0


def test_a_route_through_the_door_is_the_shortest_around_its_tips():
    walls = doorway_walls(SimConfig(scenario="doorway"))
    start, goal = np.array([[-3.0, 3.0]]), np.array([[3.0, 3.0]])
    route, length, packed = plan(walls, start, goal)
    points = np.concatenate([start, route[0]])
    for a, b in zip(points[:-1], points[1:], strict=True):  # every leg is in sight
        assert visible(*a, *b, packed.vertex, packed.next)
    door = route[0][np.abs(route[0, :, 0]) <= 0.5]
    assert len(door) and np.all(np.abs(door[:, 1]) < 0.75)  # it passes the 1.5 m door
    # through the door's upper tip (0, 0.75), pushed out by the margin: at least the two
    # straight legs to the tip, and not much more
    tip = np.array([0.0, 0.75])
    legs = np.linalg.norm(start[0] - tip) + np.linalg.norm(goal[0] - tip)
    assert legs <= length[0] <= legs + 1.0
    np.testing.assert_allclose(route[0, -1], goal[0])


def test_nodes_of_convex_corners_and_wall_tips():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    nodes = route_nodes([square], 0.5)
    np.testing.assert_allclose(nodes, [[-0.5, -0.5], [1.5, -0.5], [1.5, 1.5], [-0.5, 1.5]])
    tips = route_nodes([np.array([[0.0, 0.0], [2.0, 0.0]])], 0.5)
    assert len(tips) == 6 and np.all(np.min(np.abs(tips[:, 0] - 1.0)) >= 1.5)


def test_humans_walk_through_the_door_to_their_goals():
    # every doorway human's goal lies on the other side of the wall: with routes they get
    # there; heading straight for the goal they would slide along the wall
    config = SimConfig(scenario="doorway", awareness="courteous", time_limit=400)
    sim = CrowdSim(config, 8)
    sim.seed(list(range(8)))
    sim.reset()
    assert np.all(np.sign(sim.state.pos[:, 1:, 0]) != np.sign(sim.state.goal[:, 1:, 0]))
    stand = np.zeros((8, 2))
    for _ in range(400):
        sim.step(stand)
    at_goal = np.linalg.norm(sim.state.pos[:, 1:] - sim.state.goal[:, 1:], axis=-1) < 0.5
    assert at_goal.mean() > 0.9


def test_the_robot_s_distance_ratio_counts_from_its_route():
    sim = CrowdSim(SimConfig(scenario="doorway"), 4)
    sim.seed([0, 1, 2, 3])
    sim.reset()
    s = sim.state
    straight = np.linalg.norm(s.goal[:, 0] - s.pos[:, 0], axis=-1)
    assert np.all(s.start_dist >= straight - 1e-9)
    assert np.any(s.start_dist > straight + 0.1)  # some start-goal lines hit the wall
