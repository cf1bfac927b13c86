"""Running a node: every node's main(), and spinning with the one rclpy shutdown race it meets."""
from __future__ import annotations

from collections.abc import Callable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node

from poke_interfaces_py.settings import SettingError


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
