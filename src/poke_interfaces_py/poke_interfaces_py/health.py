"""Every node's health on /diagnostics (REP 107, SPEC §5): one DiagnosticStatus named after
the node, published at 1 Hz and at once on every change.

The 1 Hz beat is also how a node tells its peers that it is alive: the executor counts the
planner as gone once its beat has stopped (a killed process leaves its service in the ROS
graph for as long as DDS discovery takes to notice, 10-20 s). So the beat keeps the steady
clock's second also under `use_sim_time`: a simulated clock that runs ahead at
real_time_factor 0, or stops with its simulator (or has not started yet), must not make a
node look more or less alive than it is. Messages are stamped with the node's clock, or the
stamp source given (the sim bridge: its simulated clock).
"""
from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import replace

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.callback_groups import CallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from poke_interfaces_py.conversions import format_value, make_status, status_to_diagnostic
from poke_interfaces_py.domain import Level, Status
from poke_interfaces_py.names import DIAGNOSTICS_TOPIC
from poke_interfaces_py.qos import qos_for

HEALTH_PERIOD_S = 1.0


class HealthPublisher:
    """A node's health: `update` it whenever it changes; it is repeated every second.

    `counters`, if given, returns values read afresh for every publication and added to the
    status, for numbers that change too often to publish on every change (the recorder's
    messages written); a change of theirs alone publishes nothing. `stamp` gives the
    messages' stamps (default: the node's clock).
    """

    def __init__(self, node: Node, group: CallbackGroup | None = None,
                 counters: Callable[[], Mapping[str, object]] | None = None,
                 stamp: Callable[[], Time] | None = None) -> None:
        self._node = node
        self._counters = counters
        self._stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                qos_for(DIAGNOSTICS_TOPIC))
        self._lock = threading.Lock()
        self._status = Status(node.get_name(), 'starting', Level.OK)
        node.create_timer(HEALTH_PERIOD_S, self.publish, callback_group=group,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def update(self, level: Level, message: str, **values: object) -> None:
        """The node's health from now on; published at once if it changed."""
        status = make_status(self._node.get_name(), message, level, values)
        with self._lock:
            changed, self._status = status != self._status, status
        if changed:
            self.publish()

    def publish(self) -> None:
        """Publish the current health (nothing once the node's context has shut down)."""
        if not self._node.context.ok():
            return
        with self._lock:
            status = self._status
        if self._counters is not None:
            status = replace(status, values={
                **status.values, **{k: format_value(v) for k, v in self._counters().items()}})
        msg = DiagnosticArray(status=[status_to_diagnostic(status)])
        msg.header.stamp = self._stamp()
        self._publisher.publish(msg)
