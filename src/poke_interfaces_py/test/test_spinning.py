"""spin_until_shutdown: rclpy's shutdown race ends a spin like any other shutdown."""

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from poke_interfaces_py.domains import release_domain_id, reserve_domain_id
from poke_interfaces_py.spinning import spin_until_shutdown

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
