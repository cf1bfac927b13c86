"""The sim bridge's world as RViz markers: the scene for /poke_sim/scene and the object's box
for /poke_sim/object_marker (pure functions of the scenario: no node, no clock, no PyBullet).

The scene, with the conventions of `poke_interfaces_py.markers` (frame `world`, a DELETEALL
first, one (ns, id) per shape):
- ns 'table', CUBE: the table top, its upper face at z = 0;
- ns 'obstacles', CUBE, id i: obstacle i of the scenario;
- ns 'divider', CUBE, id i: the divider as the world builds it (`Divider.boxes`): the wall on
  either side of the tunnel, on the table, and the lintel above the tunnel (the last one), so
  the tunnel is the gap under the lintel;
- ns 'goal', CYLINDER: the scenario's goal region (a goal sent on /poke/goal may be another:
  /poke_planner/graph shows the one each plan was made for);
- ns 'robots', CYLINDER, and ns 'robot_names', TEXT_VIEW_FACING, id i: robot i's base;
- ns 'reach', LINE_STRIP: robot 1's reach, a circle of `arm_reach` around its base at the
  object's half height (the strike height): the planner refuses starts whose nearest contour
  point lies beyond it.
The object is ns 'object', CUBE: a box of the object's size at a planar pose.
"""
from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from poke_interfaces_py.conversions import yaw_to_quaternion
from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.markers import delete_all, goal_region_marker, marker
from poke_interfaces_py.scenario import Box, ObjectSpec, Scenario

ROBOT_BASE_DIAMETER = 0.2
ROBOT_BASE_HEIGHT = 0.1
"""The Panda's base (link 0) drawn as a cylinder of about its size (m)."""
LABEL_HEIGHT = 0.05
REACH_WIDTH = 0.004
REACH_SEGMENTS = 90

TABLE_COLOR = ColorRGBA(r=0.75, g=0.65, b=0.5, a=1.0)
OBSTACLE_COLOR = ColorRGBA(r=0.85, g=0.2, b=0.2, a=1.0)  # as PyBullet draws them
DIVIDER_COLOR = ColorRGBA(r=0.6, g=0.15, b=0.15, a=0.9)
ROBOT_COLOR = ColorRGBA(r=0.9, g=0.9, b=0.92, a=1.0)
LABEL_COLOR = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
REACH_COLOR = ColorRGBA(r=1.0, g=0.55, b=0.0, a=0.8)  # robot 1's colour in the scene pictures
OBJECT_COLOR = ColorRGBA(r=0.2, g=0.45, b=0.9, a=1.0)


def scene_markers(scenario: Scenario, arm_reach: float, stamp: Time) -> MarkerArray:
    """Table, obstacles, divider, goal region, robot bases and robot 1's reach (see the module
    docstring for the layout)."""
    table = scenario.table
    markers = [delete_all(stamp), marker(
        stamp, 'table', Marker.CUBE,
        Vector3(x=table.x_max - table.x_min, y=table.y_max - table.y_min, z=table.thickness),
        TABLE_COLOR, pose=_pose((table.x_min + table.x_max) / 2.0,
                                (table.y_min + table.y_max) / 2.0, -table.thickness / 2.0))]
    markers += [_box_marker(box, 'obstacles', i, OBSTACLE_COLOR, stamp)
                for i, box in enumerate(scenario.obstacles)]
    if scenario.divider is not None:
        markers += [_box_marker(box, 'divider', i, DIVIDER_COLOR, stamp)
                    for i, box in enumerate(scenario.divider.boxes(table))]
    markers.append(goal_region_marker(scenario.goal, stamp))
    for i, robot in enumerate(scenario.robots):
        x, y, yaw = robot.base
        markers.append(marker(
            stamp, 'robots', Marker.CYLINDER,
            Vector3(x=ROBOT_BASE_DIAMETER, y=ROBOT_BASE_DIAMETER, z=ROBOT_BASE_HEIGHT),
            ROBOT_COLOR, i, pose=_pose(x, y, ROBOT_BASE_HEIGHT / 2.0, yaw)))
        markers.append(marker(
            stamp, 'robot_names', Marker.TEXT_VIEW_FACING, Vector3(z=LABEL_HEIGHT), LABEL_COLOR,
            i, pose=_pose(x, y, ROBOT_BASE_HEIGHT + LABEL_HEIGHT), text=robot.name))
    bx, by, _ = scenario.poking_robot.base
    height = scenario.object.half_height
    circle = [Point(x=bx + arm_reach * math.cos(a), y=by + arm_reach * math.sin(a), z=height)
              for a in (2.0 * math.pi * k / REACH_SEGMENTS for k in range(REACH_SEGMENTS + 1))]
    markers.append(marker(stamp, 'reach', Marker.LINE_STRIP, Vector3(x=REACH_WIDTH),
                          REACH_COLOR, points=circle))
    return MarkerArray(markers=markers)


def object_marker(spec: ObjectSpec, pose: PlanarPose, stamp: Time) -> Marker:
    """The object as a box of its size resting on the table at `pose`."""
    return marker(stamp, 'object', Marker.CUBE, Vector3(x=spec.size[0], y=spec.size[1],
                                                        z=spec.size[2]),
                  OBJECT_COLOR, pose=_pose(pose.x, pose.y, spec.half_height, pose.yaw))


def _box_marker(box: Box, ns: str, marker_id: int, color: ColorRGBA, stamp: Time) -> Marker:
    sx, sy, sz = box.size
    return marker(stamp, ns, Marker.CUBE, Vector3(x=sx, y=sy, z=sz), color, marker_id,
                  pose=_pose(box.center[0], box.center[1], box.base_z + sz / 2.0, box.yaw))


def _pose(x: float, y: float, z: float, yaw: float = 0.0) -> Pose:
    return Pose(position=Point(x=float(x), y=float(y), z=float(z)),
                orientation=yaw_to_quaternion(yaw))
