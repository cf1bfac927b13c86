"""graph_markers: a planning graph and goal region as RViz markers (no ROS graph needed)."""
from __future__ import annotations

import pytest
from builtin_interfaces.msg import Time
from visualization_msgs.msg import Marker

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.names import WORLD_FRAME
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.nodes.graph_markers import graph_markers
from poke_planner.planning.problem import GraphSnapshot

pytestmark = pytest.mark.unit

STAMP = Time(sec=12, nanosec=345)
HEIGHT = 0.025
GOAL = GoalRegion((0.8, 0.1), 0.05)
# A root with two branches: 0 -> 1 -> 2 (the chosen path) and 0 -> 3.
GRAPH = GraphSnapshot(
    poses=(PlanarPose(0.4, -0.05, 0.0), PlanarPose(0.55, 0.0, 0.3),
           PlanarPose(0.78, 0.09, 0.5), PlanarPose(0.45, 0.2, -1.0)),
    parents=(-1, 0, 1, 0),
    path=(0, 1, 2))


def by_namespace(markers: list[Marker]) -> dict[str, Marker]:
    named = {m.ns: m for m in markers if m.action == Marker.ADD}
    assert len(named) == len(markers) - 1, 'one marker per namespace after the DELETEALL'
    return named


def xy(marker: Marker) -> list[tuple[float, float]]:
    return [(p.x, p.y) for p in marker.points]


def test_layout_deleteall_then_edges_nodes_path_goal() -> None:
    markers = graph_markers(GRAPH, GOAL, STAMP, HEIGHT).markers
    assert markers[0].action == Marker.DELETEALL
    named = by_namespace(markers)
    assert {ns: m.type for ns, m in named.items()} == {
        'edges': Marker.LINE_LIST, 'nodes': Marker.SPHERE_LIST,
        'path': Marker.LINE_STRIP, 'goal': Marker.CYLINDER}
    for marker in markers:
        assert marker.header.frame_id == WORLD_FRAME
        assert (marker.header.stamp.sec, marker.header.stamp.nanosec) == (12, 345)
    for marker in named.values():
        assert marker.color.a > 0.0 and marker.scale.x > 0.0


def test_edges_join_each_node_to_its_parent() -> None:
    edges = by_namespace(graph_markers(GRAPH, GOAL, STAMP, HEIGHT).markers)['edges']
    points = xy(edges)
    segments = {(points[i], points[i + 1]) for i in range(0, len(points), 2)}
    position = [p.position() for p in GRAPH.poses]
    assert len(points) == 2 * 3
    assert segments == {(position[0], position[1]), (position[1], position[2]),
                        (position[0], position[3])}


def test_nodes_and_path_at_object_height() -> None:
    named = by_namespace(graph_markers(GRAPH, GOAL, STAMP, HEIGHT).markers)
    assert xy(named['nodes']) == [p.position() for p in GRAPH.poses]
    assert xy(named['path']) == [GRAPH.poses[i].position() for i in GRAPH.path]
    for ns in ('edges', 'nodes', 'path'):
        assert all(p.z == HEIGHT for p in named[ns].points)


def test_goal_is_a_disc_of_the_tolerance_radius_on_the_table() -> None:
    goal = by_namespace(graph_markers(GRAPH, GOAL, STAMP, HEIGHT).markers)['goal']
    assert (goal.pose.position.x, goal.pose.position.y) == GOAL.position
    assert goal.scale.x == goal.scale.y == pytest.approx(2 * GOAL.tolerance)
    assert 0.0 < goal.scale.z < 0.01
    assert goal.pose.position.z == pytest.approx(goal.scale.z / 2)


@pytest.mark.parametrize('graph, namespaces', [
    (GraphSnapshot(), {'goal'}),
    (GraphSnapshot(poses=GRAPH.poses[:1], parents=(-1,)), {'nodes', 'goal'}),
    (GraphSnapshot(poses=GRAPH.poses, parents=GRAPH.parents), {'edges', 'nodes', 'goal'}),
], ids=['empty', 'root only', 'no path (search failed)'])
def test_markers_with_nothing_to_draw_are_left_out(graph: GraphSnapshot,
                                                   namespaces: set[str]) -> None:
    markers = graph_markers(graph, GOAL, STAMP, HEIGHT).markers
    assert markers[0].action == Marker.DELETEALL
    assert set(by_namespace(markers)) == namespaces
