"""A planning graph as RViz markers for /poke_planner/graph (a pure function: no node, no clock).

One MarkerArray per planning run, every marker in frame `world` with the run's stamp:
- a DELETEALL first, so markers of the previous run disappear;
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
from geometry_msgs.msg import Point, Pose, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from poke_interfaces_py.names import WORLD_FRAME
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.planning.problem import GraphSnapshot

EDGE_WIDTH = 0.002
NODE_DIAMETER = 0.008
PATH_WIDTH = 0.006
GOAL_THICKNESS = 0.002
"""Marker sizes (m): thin edges, nodes a little wider, the chosen path the boldest line."""

EDGE_COLOR = ColorRGBA(r=0.55, g=0.6, b=0.7, a=0.8)
NODE_COLOR = ColorRGBA(r=0.2, g=0.35, b=0.8, a=1.0)
PATH_COLOR = ColorRGBA(r=0.1, g=0.75, b=0.2, a=1.0)
GOAL_COLOR = ColorRGBA(r=0.95, g=0.6, b=0.1, a=0.35)


def graph_markers(graph: GraphSnapshot, goal: GoalRegion, stamp: Time,
                  height: float) -> MarkerArray:
    """The markers of `graph` and `goal` (see the module docstring for the layout)."""
    points = [Point(x=float(p.x), y=float(p.y), z=float(height)) for p in graph.poses]
    edges = [end for child, parent in enumerate(graph.parents) if parent >= 0
             for end in (points[parent], points[child])]
    path = [points[i] for i in graph.path]
    markers = [Marker(header=_header(stamp), action=Marker.DELETEALL)]
    if edges:
        markers.append(_marker(stamp, 'edges', Marker.LINE_LIST, Vector3(x=EDGE_WIDTH),
                               EDGE_COLOR, points=edges))
    if points:
        markers.append(_marker(stamp, 'nodes', Marker.SPHERE_LIST,
                               Vector3(x=NODE_DIAMETER, y=NODE_DIAMETER, z=NODE_DIAMETER),
                               NODE_COLOR, points=points))
    if len(path) >= 2:
        markers.append(_marker(stamp, 'path', Marker.LINE_STRIP, Vector3(x=PATH_WIDTH),
                               PATH_COLOR, points=path))
    diameter = 2.0 * float(goal.tolerance)
    disc = Pose(position=Point(x=float(goal.position[0]), y=float(goal.position[1]),
                               z=GOAL_THICKNESS / 2.0))
    markers.append(_marker(stamp, 'goal', Marker.CYLINDER,
                           Vector3(x=diameter, y=diameter, z=GOAL_THICKNESS), GOAL_COLOR,
                           pose=disc))
    return MarkerArray(markers=markers)


def _header(stamp: Time) -> Header:
    # A fresh Time per marker, so that markers never alias one stamp object.
    return Header(stamp=Time(sec=stamp.sec, nanosec=stamp.nanosec), frame_id=WORLD_FRAME)


def _marker(stamp: Time, ns: str, kind: int, scale: Vector3, color: ColorRGBA,
            **fields: object) -> Marker:
    return Marker(header=_header(stamp), ns=ns, id=0, type=kind, action=Marker.ADD,
                  scale=scale, color=color, **fields)
