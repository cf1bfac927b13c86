"""recorder_node: records the stack's topics into a rosbag2 bag (MCAP storage, version 9).

    ros2 run poke_planner recorder_node --ros-args -p output:=runs/20250101-120000-s3 \
        [-p "topics:=[/poke/goal, /poke/object_pose]"]

ros2bag is not on PyPI, so this node stands in for `ros2 bag record`. It subscribes to each
topic with `raw=True` — the callback gets the CDR bytes as they arrived, nothing is
deserialized and serialized again — using the topic's contract QoS, so latched topics
(transient local) also deliver the message published before the recorder started. Each
message is written with its receive time. The bag is closed (index and metadata.yaml
written) on Ctrl-C and on SIGTERM alike; see `main`.
"""
from __future__ import annotations

import copy
import signal
from functools import partial
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime,
)
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from poke_interfaces_py import names
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.spinning import spin_until_shutdown
from poke_planner.bag_writer import BagWriter, BagWriterError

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
}
"""Message type of every contract topic (SPEC §5 and the strike seam)."""

RECORDING_DEPTH = 100
"""Subscription queue depth: the recorder must not drop a burst while it writes."""


class RecorderConfigError(ValueError):
    """The node's parameters do not describe a recording; the text says what to change."""


def message_type_name(msg_type: type) -> str:
    """The ROS 2 type name of a message class, e.g. 'geometry_msgs/msg/PoseStamped'."""
    package, interface = msg_type.__module__.split('.')[:2]
    return f'{package}/{interface}/{msg_type.__name__}'


def offered_qos(profile: QoSProfile) -> Qos:
    """`profile` in the form rosbag2 stores as a topic's offered QoS (used on playback)."""
    def time(duration: Duration) -> QosTime:
        return QosTime(*divmod(duration.nanoseconds, 1_000_000_000))

    return Qos(history=QosHistory[profile.history.name], depth=profile.depth,
               reliability=QosReliability[profile.reliability.name],
               durability=QosDurability[profile.durability.name],
               deadline=time(profile.deadline), lifespan=time(profile.lifespan),
               liveliness=QosLiveliness[profile.liveliness.name],
               liveliness_lease_duration=time(profile.liveliness_lease_duration),
               avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def recording_qos(topic: str) -> QoSProfile:
    """The contract profile of `topic` with a deep queue (depth does not affect matching)."""
    profile = copy.copy(qos_for(topic))
    profile.depth = max(profile.depth, RECORDING_DEPTH)
    return profile


class RecorderNode(Node):
    """Writes every message of the chosen topics, as received, into one new bag."""

    def __init__(self) -> None:
        super().__init__('recorder_node')
        self.declare_parameter('output', '', ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True,
            description='bag directory to create; must not exist yet'))
        self.declare_parameter('topics', list(names.TOPICS), ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING_ARRAY, read_only=True,
            description='topics to record (default: every topic of the stack)'))
        output = self.get_parameter('output').value
        topics = list(dict.fromkeys(self.get_parameter('topics').value))
        if not output:
            raise RecorderConfigError(
                "parameter 'output' is required: the bag directory to create")
        unknown = [t for t in topics if t not in TOPIC_TYPES]
        if unknown or not topics:
            raise RecorderConfigError(
                f"parameter 'topics' must list topics of the stack, got {unknown or topics} "
                f"(recordable: {', '.join(TOPIC_TYPES)})")

        self.bag = BagWriter(Path(output))
        self._seen: set[str] = set()
        for topic in topics:
            msg_type = TOPIC_TYPES[topic]
            self.bag.add_topic(topic, message_type_name(msg_type), [offered_qos(qos_for(topic))])
            self.create_subscription(msg_type, topic, partial(self._on_message, topic),
                                     recording_qos(topic), raw=True)
        self.get_logger().info(f'recording {len(topics)} topics into {self.bag.path}')

    def _on_message(self, topic: str, data: bytes) -> None:
        if self.bag.write(topic, self.get_clock().now().nanoseconds, data) \
                and topic not in self._seen:
            self._seen.add(topic)
            self.get_logger().info(f'first message on {topic}')

    def close(self) -> None:
        """Close the bag once and log how many messages it holds per topic (after destroy_node)."""
        if self.bag.close():
            counts = self.bag.counts()
            detail = ', '.join(f'{topic}: {n}' for topic, n in counts.items())
            self.get_logger().info(
                f'closed bag {self.bag.path}: {sum(counts.values())} messages ({detail})')


def _leave_shutdown_to_rclpy(signum: int, frame: object) -> None:
    """Python handler for SIGINT/SIGTERM; rclpy's own handlers chain to it and do the work."""


def main(args: list[str] | None = None) -> int:
    """Record until Ctrl-C or SIGTERM, then close the bag; 1 if the parameters are unusable.

    rclpy (Jazzy) handles SIGINT and SIGTERM by shutting its contexts down, which makes
    `spin` raise ExternalShutdownException between two callbacks, and then calls the
    Python handler that was there before. Installing a do-nothing handler for both signals
    *before* `rclpy.init` therefore replaces Python's default SIGINT behaviour (a
    KeyboardInterrupt at an arbitrary point, possibly halfway through a bag write) with
    the same clean path for both signals, and a second Ctrl-C cannot interrupt `close()`.
    """
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _leave_shutdown_to_rclpy)
    rclpy.init(args=args)
    node = None
    try:
        node = RecorderNode()
        spin_until_shutdown(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (RecorderConfigError, BagWriterError) as exc:
        get_logger('recorder_node').error(str(exc))
        return 1
    finally:
        if node is not None:
            # Subscriptions go first, so nothing writes during close(); and the closing log
            # line then does not try to reach /rosout through the already shut down context.
            node.destroy_node()
            node.close()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
