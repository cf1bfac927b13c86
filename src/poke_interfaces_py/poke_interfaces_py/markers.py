"""The stack's RViz marker conventions, shared by the planner's /poke_planner/graph and the
sim bridge's /poke_sim/scene (pure functions: no node, no clock).

Every marker is in frame `world` with the stamp it is given (a fresh Time per marker, so
markers never alias one stamp object) and one (ns, id) per shape; an array starts with a
DELETEALL, so that a new one replaces the previous one in RViz instead of adding to it.
Flat shapes lie on the table (z = 0 is its top); the goal region is the same disc in both.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker

from poke_interfaces_py.names import WORLD_FRAME
from poke_interfaces_py.scenario import GoalRegion

GOAL_THICKNESS = 0.002
"""Height of the goal region's disc (m): flat on the table, still visible from the side."""

GOAL_COLOR = ColorRGBA(r=0.95, g=0.6, b=0.1, a=0.35)


def header(stamp: Time) -> Header:
    """A header in frame `world` with its own copy of `stamp`."""
    return Header(stamp=Time(sec=stamp.sec, nanosec=stamp.nanosec), frame_id=WORLD_FRAME)


def delete_all(stamp: Time) -> Marker:
    """The marker that clears what the previous array of a topic drew."""
    return Marker(header=header(stamp), action=Marker.DELETEALL)


def marker(stamp: Time, ns: str, kind: int, scale: Vector3, color: ColorRGBA,
           marker_id: int = 0, **fields: object) -> Marker:
    """One shape to add: `kind` is a Marker type; `fields` are further Marker fields (pose,
    points, text)."""
    return Marker(header=header(stamp), ns=ns, id=marker_id, type=kind, action=Marker.ADD,
                  scale=scale, color=color, **fields)


def goal_region_marker(goal: GoalRegion, stamp: Time) -> Marker:
    """ns 'goal', CYLINDER: the goal region, a flat disc of radius `tolerance` on the table."""
    diameter = 2.0 * float(goal.tolerance)
    disc = Pose(position=Point(x=float(goal.position[0]), y=float(goal.position[1]),
                               z=GOAL_THICKNESS / 2.0))
    return marker(stamp, 'goal', Marker.CYLINDER,
                  Vector3(x=diameter, y=diameter, z=GOAL_THICKNESS), GOAL_COLOR, pose=disc)
