"""Spinning a node until shutdown, with the one rclpy shutdown race every node's main() meets."""
from __future__ import annotations

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node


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
