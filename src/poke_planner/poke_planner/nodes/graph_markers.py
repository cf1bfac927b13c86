"""A planning graph as RViz markers for /poke_planner/graph (a pure function: no node, no clock).

One MarkerArray per planning run, with the run's stamp and the conventions of
`poke_interfaces_py.markers` (frame `world`, a DELETEALL first, so markers of the previous
run disappear):
- ns 'edges', LINE_LIST: one segment from each node to its parent;
- ns 'nodes', SPHERE_LIST: every node's position;
- ns 'path', LINE_STRIP: the chosen path, start to goal;
- ns 'goal', CYLINDER: the goal region, a flat disc of radius `tolerance` on the table.
A marker with nothing to draw (no edges, no path) is left out: RViz warns about lines with
fewer than two points. Graph markers are drawn at `height` (the object's half height, where
the path's poses are); the goal disc lies on the table.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from poke_interfaces_py.markers import delete_all, goal_region_marker, marker
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.planning.problem import GraphSnapshot

EDGE_WIDTH = 0.002
NODE_DIAMETER = 0.008
PATH_WIDTH = 0.006
"""Marker sizes (m): thin edges, nodes a little wider, the chosen path the boldest line."""

EDGE_COLOR = ColorRGBA(r=0.55, g=0.6, b=0.7, a=0.8)
NODE_COLOR = ColorRGBA(r=0.2, g=0.35, b=0.8, a=1.0)
PATH_COLOR = ColorRGBA(r=0.1, g=0.75, b=0.2, a=1.0)


def graph_markers(graph: GraphSnapshot, goal: GoalRegion, stamp: Time,
                  height: float) -> MarkerArray:
    """The markers of `graph` and `goal` (see the module docstring for the layout)."""
    points = [Point(x=float(p.x), y=float(p.y), z=float(height)) for p in graph.poses]
    edges = [end for child, parent in enumerate(graph.parents) if parent >= 0
             for end in (points[parent], points[child])]
    path = [points[i] for i in graph.path]
    markers = [delete_all(stamp)]
    if edges:
        markers.append(marker(stamp, 'edges', Marker.LINE_LIST, Vector3(x=EDGE_WIDTH),
                              EDGE_COLOR, points=edges))
    if points:
        markers.append(marker(stamp, 'nodes', Marker.SPHERE_LIST,
                              Vector3(x=NODE_DIAMETER, y=NODE_DIAMETER, z=NODE_DIAMETER),
                              NODE_COLOR, points=points))
    if len(path) >= 2:
        markers.append(marker(stamp, 'path', Marker.LINE_STRIP, Vector3(x=PATH_WIDTH),
                              PATH_COLOR, points=path))
    markers.append(goal_region_marker(goal, stamp))
    return MarkerArray(markers=markers)
