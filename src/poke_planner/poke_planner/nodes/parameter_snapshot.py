"""The parameters of another node, read once through its standard parameter services.

What `ros2 param dump` does, as a node: list_parameters, then get_parameters of every name
listed, both through rclpy's AsyncParameterClient. The recorder keeps one snapshot per stack
node and stores each in its bag as soon as the node has appeared and answered.
"""
from __future__ import annotations

import time
from collections.abc import Callable

from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.task import Future

RETRY_S = 1.0
"""A request unanswered this long is sent again (both are idempotent): a request sent just as
DDS matched the service may never reach it (README, 'A parameter call unanswered for 1 s')."""

Values = dict[str, object]


class ParameterSnapshot:
    """The parameters of `remote` (a node name, resolved like a service name), read once.

    Call `poll()` periodically (a timer): it sends the next request once the node's parameter
    services are ready and resends one left unanswered for RETRY_S. When the values have
    arrived, `on_read(self.name, values)` is called once, on the executor's thread, with the
    node's fully qualified name and {parameter name: Python value}.
    """

    def __init__(self, node: Node, remote: str, on_read: Callable[[str, Values], None]) -> None:
        self._client = AsyncParameterClient(node, remote)
        self.name = node.resolve_service_name(remote, only_expand=True)
        self._on_read = on_read
        self._sent_at: float | None = None  # monotonic time the request on its way was sent
        self._names: list[str] | None = None  # listed parameter names, once answered
        self.values: Values | None = None

    @property
    def done(self) -> bool:
        return self.values is not None

    def poll(self) -> None:
        """Send the next request if its service is ready; resend one unanswered for RETRY_S."""
        if self.done or not self._client.services_are_ready():
            return
        if self._sent_at is not None and time.monotonic() - self._sent_at < RETRY_S:
            return
        self._sent_at = time.monotonic()
        if self._names is None:
            self._client.list_parameters(callback=self._on_list)
        else:
            self._client.get_parameters(self._names, callback=self._on_get)

    def _on_list(self, future: Future) -> None:
        response: ListParameters.Response | None = future.result()
        if response is None or self._names is not None:
            return  # failed (poll resends) or answered twice
        self._names = list(response.result.names)
        self._sent_at = None
        self.poll()

    def _on_get(self, future: Future) -> None:
        response: GetParameters.Response | None = future.result()
        if response is None or self.done:
            return
        self.values = {name: parameter_value_to_python(value)
                       for name, value in zip(self._names, response.values)}
        self._on_read(self.name, self.values)
