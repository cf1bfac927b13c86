"""Running a node: every node's main(), and spinning with the one rclpy shutdown race it meets."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.task import Task

from poke_interfaces_py.settings import SettingError

HANDOVER_POLL_S = 0.0005
"""How often the spin thread looks whether the pool has started the callback it handed over."""
HANDOVER_TIMEOUT_S = 0.1
"""Longest it waits for that (all pool threads busy): then it goes on as rclpy would."""


class SteadyMultiThreadedExecutor(MultiThreadedExecutor):
    """rclpy's MultiThreadedExecutor without the busy loop of ros2/rclpy#1452, which Jazzy's
    rclpy 7.1.6 still has (fixed upstream by ros2/rclpy#1547): a callback handed to the thread
    pool counts as ready work until a pool thread starts it, so spin hands it over again and
    again, holding the GIL the pool threads need to start it. An idle stack (sim bridge,
    planner, executor) spent 1.3 of this machine's 2 cores on that. Before it looks for more
    work, this executor waits until the callback it handed over last has started."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._handed: Task | None = None

    def wait_for_ready_callbacks(self, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        handed = self._handed
        if handed is not None:
            deadline = time.monotonic() + HANDOVER_TIMEOUT_S
            while not (handed.executing() or handed.done()) and time.monotonic() < deadline:
                time.sleep(HANDOVER_POLL_S)
        ready = super().wait_for_ready_callbacks(*args, **kwargs)
        self._handed = ready[0]
        return ready


def spin_until_shutdown(node: Node, executor: Executor | None = None) -> None:
    """`rclpy.spin(node, executor)`, ending with ExternalShutdownException whenever a signal
    (Ctrl-C, SIGTERM) shut the context down.

    rclpy's signal handler can shut the context down just as spin builds its next wait set;
    rclpy then raises RCLError (a RuntimeError) instead of ExternalShutdownException
    (ros2/ros2cli#854 works around the same race). Both are the same clean stop, so callers
    keep the one `except (KeyboardInterrupt, ExternalShutdownException)` of ros2/examples.
    """
    try:
        rclpy.spin(node, executor)
    except RuntimeError as exc:
        if rclpy.ok(context=node.context):
            raise
        raise ExternalShutdownException() from exc


def run_node(node_type: Callable[[], Node], name: str, args: list[str] | None = None,
             executor_type: Callable[[], Executor] | None = None) -> int:
    """Every node's main(), as ros2/examples writes it: init, build the node, spin until
    Ctrl-C or SIGTERM, destroy the node and shut down. A SettingError while the node is built
    (a parameter it cannot start with) is logged as 'cannot start: …' and makes the exit
    code 1."""
    rclpy.init(args=args)
    node = None
    try:
        node = node_type()
        spin_until_shutdown(node, None if executor_type is None else executor_type())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SettingError as exc:
        if node is not None:
            raise
        rclpy.logging.get_logger(name).error(f'cannot start: {exc}')
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
