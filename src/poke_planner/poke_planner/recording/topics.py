"""The stack's recordable topics and their message types (SPEC §5, the strike seam, and ROS 2's
/rosout and /clock)."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import Log
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from poke_interfaces_py import names

TOPIC_TYPES: dict[str, type] = {
    names.GOAL_TOPIC: PoseStamped,
    names.OBJECT_POSE_TOPIC: PoseStamped,
    names.JOINT_STATES_TOPIC: JointState,
    names.PLANNER_PATH_TOPIC: PathMsg,
    names.PLANNER_POKE_SEQUENCE_TOPIC: MultiDOFJointTrajectory,
    names.PLANNER_STATUS_TOPIC: DiagnosticStatus,
    names.PLANNER_GRAPH_TOPIC: MarkerArray,
    names.EXECUTOR_STATUS_TOPIC: DiagnosticStatus,
    names.STRIKE_TOPIC: MultiDOFJointTrajectory,
    names.STRIKE_STATUS_TOPIC: DiagnosticStatus,
    names.DIAGNOSTICS_TOPIC: DiagnosticArray,
    names.ROSOUT_TOPIC: Log,
    names.CLOCK_TOPIC: Clock,
    names.SCENE_TOPIC: MarkerArray,
    names.OBJECT_MARKER_TOPIC: Marker,
}
"""Message type of every topic of `names.TOPICS`."""


def message_type_name(msg_type: type) -> str:
    """The ROS 2 type name of a message class, e.g. 'geometry_msgs/msg/PoseStamped'."""
    package, interface = msg_type.__module__.split('.')[:2]
    return f'{package}/{interface}/{msg_type.__name__}'
