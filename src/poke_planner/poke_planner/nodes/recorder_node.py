"""recorder_node: records the stack's topics into a rosbag2 bag (MCAP storage, version 9).

    ros2 run poke_planner recorder_node --ros-args -p output:=runs/20250101-120000-s3 \
        [-p "topics:=[/poke/goal, /poke/object_pose]"]

ros2bag is not on PyPI, so this node stands in for `ros2 bag record`. It subscribes to each
topic with `raw=True` — the callback gets the CDR bytes as they arrived, nothing is
deserialized and serialized again — using the topic's contract QoS, so latched topics
(transient local) also deliver the message published before the recorder started; /rosout
too, whose publishers keep each node's last 10 s of log lines. Each message is written with
its receive time by the node's clock: with `use_sim_time: true` the simulated time of the
sim bridge's /clock (0 until the first one arrives), so that a bag of a run at
real_time_factor 0 has the simulated timeline. The bag is closed (index and metadata.yaml
written) on Ctrl-C and on SIGTERM alike; see `main`.

So that a bag explains itself (`recording.run_metadata`), its metadata gets the project's
version and the start time at once, and every node of `nodes` its parameters as soon as
that node has appeared and answered on its parameter services (`ParameterSnapshot`); the
`scenario` parameter of `scenario_node` names the scenario file whose text is stored.
Like every node, the recorder reports its health on /diagnostics: `recording`, the bag, the
nodes whose parameters it holds (`parameters_of`), the scenario and the messages written.
"""
from __future__ import annotations

import copy
import signal
from dataclasses import dataclass
from datetime import datetime, timezone
from functools import partial
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime,
)

from poke_interfaces_py import names
from poke_interfaces_py.domain import Level
from poke_interfaces_py.health import HealthPublisher
from poke_interfaces_py.parameters import declare_settings
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario_loader import ScenarioError
from poke_interfaces_py.settings import SettingError, setting
from poke_interfaces_py.spinning import run_node
from poke_planner.nodes.parameter_snapshot import ParameterSnapshot, Values
from poke_planner.recording.bag_writer import BagWriter, BagWriterError
from poke_planner.recording.run_metadata import (
    parameters_metadata, recording_metadata, scenario_metadata,
)
from poke_planner.recording.topics import TOPIC_TYPES, message_type_name

NODE_NAME = 'recorder_node'

RECORDING_DEPTH = 100
"""Subscription queue depth: the recorder must not drop a burst while it writes."""
POLL_S = 0.2
"""How often the parameter services of the nodes not read yet are looked for."""
SIM_BRIDGE_NODE = 'sim_bridge_node'
"""The node that runs the scenario, so the one whose `scenario` parameter names its file."""
STACK_NODES = [SIM_BRIDGE_NODE, 'planner_node', 'executor_node']


@dataclass(frozen=True)
class RecorderParameters:
    """Where to record, what, and whose parameters go into the bag's metadata (read-only)."""

    output: str = setting('', 'bag directory to create; must not exist yet')
    topics: list[str] = setting(list(names.TOPICS),
                                'topics to record (default: every topic of the stack)')
    nodes: list[str] = setting(STACK_NODES, "nodes whose parameters the bag's metadata stores, "
                               'read through their parameter services when they appear')
    scenario_node: str = setting(SIM_BRIDGE_NODE, "node of 'nodes' whose 'scenario' parameter "
                                 "names the scenario file the bag's metadata stores ('': none)")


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
            parameters = self._read_parameters()
            self.bag = BagWriter(Path(parameters.output))
        except BagWriterError as exc:
            super().destroy_node()
            raise SettingError(f"parameter 'output': {exc}") from None
        except SettingError:
            super().destroy_node()
            raise
        self._seen: set[str] = set()
        for topic in parameters.topics:
            msg_type = TOPIC_TYPES[topic]
            self.bag.add_topic(topic, message_type_name(msg_type), [offered_qos(qos_for(topic))])
            self.create_subscription(msg_type, topic, partial(self._on_message, topic),
                                     recording_qos(topic), raw=True)
        self._store(recording_metadata(datetime.now(timezone.utc)))
        self._snapshots = [ParameterSnapshot(self, node, self._on_parameters)
                           for node in parameters.nodes]
        self._scenario_node = (self.resolve_service_name(parameters.scenario_node,
                                                         only_expand=True)
                               if parameters.scenario_node else None)
        self._scenario = ''
        self._problem = ''
        self._health = HealthPublisher(self, counters=lambda: {
            'messages': sum(self.bag.counts().values())})
        self._report_health()
        # Steady, not the node's clock: under use_sim_time that stands at 0 until the sim
        # bridge's /clock arrives, and the recorder starts first.
        self._poll_timer = self.create_timer(POLL_S, self._poll_parameters,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'recording {len(parameters.topics)} topics into {self.bag.path}')

    def _read_parameters(self) -> RecorderParameters:
        """The recorder's parameters, topics deduplicated; SettingError if they make no
        recording."""
        parameters: RecorderParameters = declare_settings(self, RecorderParameters)
        topics = list(dict.fromkeys(parameters.topics))
        if not parameters.output:
            raise SettingError("parameter 'output' is required: the bag directory to create")
        unknown = [t for t in topics if t not in TOPIC_TYPES]
        if unknown or not topics:
            raise SettingError(
                f"parameter 'topics' must list topics of the stack, got {unknown or topics} "
                f"(recordable: {', '.join(TOPIC_TYPES)})")
        if parameters.scenario_node and parameters.scenario_node not in parameters.nodes:
            raise SettingError(f"parameter 'scenario_node' must be one of 'nodes' "
                               f"{parameters.nodes} or '', got {parameters.scenario_node!r}")
        return RecorderParameters(output=parameters.output, topics=topics,
                                  nodes=list(dict.fromkeys(parameters.nodes)),
                                  scenario_node=parameters.scenario_node)

    def _store(self, entries: dict[str, str]) -> None:
        for key, value in entries.items():
            self.bag.set_metadata(key, value)

    def _poll_parameters(self) -> None:
        for snapshot in self._snapshots:
            snapshot.poll()
        if all(snapshot.done for snapshot in self._snapshots):
            self._poll_timer.cancel()

    def _on_parameters(self, node: str, values: Values) -> None:
        """A node's parameters have arrived: into the metadata, with the scenario they name."""
        self._store(parameters_metadata(node, values))
        self.get_logger().info(f'stored the {len(values)} parameters of {node}')
        if node == self._scenario_node:
            self._store_scenario(node, values.get('scenario'))
        self._report_health()

    def _store_scenario(self, node: str, source: object) -> None:
        """Store the scenario file that `source`, the node's `scenario` parameter, names; or
        say why not, in the log and the health."""
        try:
            if not isinstance(source, str):
                raise ScenarioError(f'{node} has no string parameter scenario')
            self._store(scenario_metadata(source))
        except ScenarioError as exc:
            self._problem = f'no scenario stored: {exc}'
            self.get_logger().warning(self._problem)
            return
        self._scenario = source
        self.get_logger().info(f'stored the scenario {source}')

    def _report_health(self) -> None:
        read = [s.name for s in self._snapshots if s.done]
        self._health.update(Level.WARN if self._problem else Level.OK, 'recording',
                            bag=self.bag.path, topics=len(self.bag.counts()),
                            parameters_of=','.join(read), scenario=self._scenario,
                            **({'problem': self._problem} if self._problem else {}))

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
