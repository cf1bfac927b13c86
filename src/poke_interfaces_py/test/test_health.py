"""A node's health beat is the steady clock's, also under a simulated clock that stands still."""
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from poke_interfaces_py.domain import Level
from poke_interfaces_py.domains import release_domain_id, reserve_domain_id
from poke_interfaces_py.health import HEALTH_PERIOD_S, HealthPublisher
from poke_interfaces_py.names import DIAGNOSTICS_TOPIC
from poke_interfaces_py.qos import qos_for

pytestmark = pytest.mark.unit


@pytest.fixture
def context(monkeypatch: pytest.MonkeyPatch):
    """A private context on this host only, on a domain of this process's own."""
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    context = Context()
    domain = reserve_domain_id()
    rclpy.init(context=context, domain_id=domain)
    yield context
    rclpy.try_shutdown(context=context)
    release_domain_id(domain)


def test_the_beat_goes_on_under_sim_time_before_any_clock(context):
    """No /clock is published: the node's ROS time stays 0, its beat must not stop."""
    node = rclpy.create_node('health_test', context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True)])
    health = HealthPublisher(node)
    received: list[DiagnosticArray] = []
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, received.append,
                             qos_for(DIAGNOSTICS_TOPIC))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 10 * HEALTH_PERIOD_S
        while not received and time.monotonic() < deadline:  # matched: the first beat arrived
            executor.spin_once(timeout_sec=0.05)
        started, first = time.monotonic(), len(received)
        health.update(Level.OK, 'ready')  # published at once, then every period
        while len(received) < first + 3 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert len(received) >= first + 3, f'{len(received) - first} messages, not 3'
        assert time.monotonic() - started < 3 * HEALTH_PERIOD_S
        assert node.get_clock().now().nanoseconds == 0  # the simulated clock never moved
        assert received[-1].status[0].message == 'ready'
        assert (received[-1].header.stamp.sec, received[-1].header.stamp.nanosec) == (0, 0)
    finally:
        executor.shutdown()
        node.destroy_node()
