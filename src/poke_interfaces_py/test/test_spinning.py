"""spin_until_shutdown: rclpy's shutdown race ends a spin like any other shutdown; the nodes'
multi-threaded executor hands each callback over once, and still runs callbacks side by side."""

import threading
import time
from typing import Any

import pytest
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from poke_interfaces_py.domains import release_domain_id, reserve_domain_id
from poke_interfaces_py.spinning import SteadyMultiThreadedExecutor, spin_until_shutdown

pytestmark = pytest.mark.unit


class RacingExecutor(SingleThreadedExecutor):
    """Fails its first spin_once the way rclpy does when a signal shuts the context down
    while the wait set is being built (optionally without shutting it down)."""

    def __init__(self, context: Context, shut_down: bool) -> None:
        super().__init__(context=context)
        self.shut_down = shut_down

    def spin_once(self, timeout_sec: float | None = None) -> None:
        if self.shut_down:
            rclpy.shutdown(context=self.context)
        raise RuntimeError('failed to initialize wait set: the given context is not valid')


@pytest.fixture
def node(monkeypatch: pytest.MonkeyPatch):
    """A node in a private context on this host only, on a domain of this process's own."""
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    context = Context()
    domain = reserve_domain_id()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('spinning_test', context=context)
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    release_domain_id(domain)


def test_the_wait_set_error_after_a_shutdown_is_an_external_shutdown(node):
    with pytest.raises(ExternalShutdownException):
        spin_until_shutdown(node, RacingExecutor(node.context, shut_down=True))


def test_the_same_error_while_the_context_is_ok_propagates(node):
    with pytest.raises(RuntimeError, match='wait set'):
        spin_until_shutdown(node, RacingExecutor(node.context, shut_down=False))


class CountingExecutor(SteadyMultiThreadedExecutor):
    """Counts the callbacks it hands to its thread pool."""

    def __init__(self, context: Context) -> None:
        super().__init__(num_threads=4, context=context)
        self.handed = 0

    def wait_for_ready_callbacks(self, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        ready = super().wait_for_ready_callbacks(*args, **kwargs)
        self.handed += 1
        return ready


def spin_for(executor: SteadyMultiThreadedExecutor, seconds: float,
             done: threading.Event | None = None) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not (done and done.is_set()):
        executor.spin_once(timeout_sec=0.05)


def test_the_nodes_executor_hands_each_callback_over_once(node):
    # rclpy 7.1.6's MultiThreadedExecutor hands a callback over again and again until a pool
    # thread starts it (ros2/rclpy#1452): the handovers outnumber the callbacks.
    ran: list[float] = []
    node.create_timer(0.01, lambda: ran.append(time.monotonic()))
    executor = CountingExecutor(node.context)
    executor.add_node(node)
    try:
        spin_for(executor, 1.0)
    finally:
        executor.shutdown()
    assert len(ran) >= 20
    assert executor.handed <= len(ran) + 2, (executor.handed, len(ran))


def test_the_nodes_executor_runs_a_callback_while_another_waits_for_it(node):
    group = ReentrantCallbackGroup()
    released, finished = threading.Event(), threading.Event()

    def waiting() -> None:  # a service callback waiting for a worker, say
        if released.wait(timeout=5.0):
            finished.set()

    once = node.create_timer(0.01, lambda: (once.cancel(), waiting()), callback_group=group)
    node.create_timer(0.05, released.set, callback_group=group)
    executor = CountingExecutor(node.context)
    executor.add_node(node)
    try:
        spin_for(executor, 5.0, finished)
    finally:
        executor.shutdown()
    assert finished.is_set()
