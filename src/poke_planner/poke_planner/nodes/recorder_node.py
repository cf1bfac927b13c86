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
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime,
)

from poke_interfaces_py import names
from poke_interfaces_py.parameters import declare_settings
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.settings import SettingError, setting
from poke_interfaces_py.spinning import run_node
from poke_planner.recording.bag_writer import BagWriter, BagWriterError
from poke_planner.recording.topics import TOPIC_TYPES, message_type_name

NODE_NAME = 'recorder_node'

RECORDING_DEPTH = 100
"""Subscription queue depth: the recorder must not drop a burst while it writes."""


@dataclass(frozen=True)
class RecorderParameters:
    """Where to record and what (both read-only)."""

    output: str = setting('', 'bag directory to create; must not exist yet')
    topics: list[str] = setting(list(names.TOPICS),
                                'topics to record (default: every topic of the stack)')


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

    def __init__(self, *, context: Context | None = None,
                 parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, context=context, parameter_overrides=parameter_overrides)
        try:
            output, topics = self._read_parameters()
            self.bag = BagWriter(Path(output))
        except BagWriterError as exc:
            super().destroy_node()
            raise SettingError(f"parameter 'output': {exc}") from None
        except SettingError:
            super().destroy_node()
            raise
        self._seen: set[str] = set()
        for topic in topics:
            msg_type = TOPIC_TYPES[topic]
            self.bag.add_topic(topic, message_type_name(msg_type), [offered_qos(qos_for(topic))])
            self.create_subscription(msg_type, topic, partial(self._on_message, topic),
                                     recording_qos(topic), raw=True)
        self.get_logger().info(f'recording {len(topics)} topics into {self.bag.path}')

    def _read_parameters(self) -> tuple[str, list[str]]:
        """The bag directory and the topics to record; SettingError if they make no recording."""
        parameters: RecorderParameters = declare_settings(self, RecorderParameters)
        topics = list(dict.fromkeys(parameters.topics))
        if not parameters.output:
            raise SettingError("parameter 'output' is required: the bag directory to create")
        unknown = [t for t in topics if t not in TOPIC_TYPES]
        if unknown or not topics:
            raise SettingError(
                f"parameter 'topics' must list topics of the stack, got {unknown or topics} "
                f"(recordable: {', '.join(TOPIC_TYPES)})")
        return parameters.output, topics

    def _on_message(self, topic: str, data: bytes) -> None:
        if self.bag.write(topic, self.get_clock().now().nanoseconds, data) \
                and topic not in self._seen:
            self._seen.add(topic)
            self.get_logger().info(f'first message on {topic}')

    def destroy_node(self) -> None:
        """Destroy the subscriptions first, so that nothing writes while the bag is closed."""
        super().destroy_node()
        self.close()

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
    return run_node(RecorderNode, NODE_NAME, args)


if __name__ == '__main__':
    raise SystemExit(main())
