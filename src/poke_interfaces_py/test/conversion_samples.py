"""Sample poses, pokes and plans shared by the conversion tests, and their comparisons."""
import math

import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message

from poke_interfaces_py.domain import PlanarPose, PokeAction, PokePlan

STAMP = Time(sec=1_700_000_000, nanosec=123_456_789)
HALF_HEIGHT = 0.025
YAWS = [0.0, 0.3, -1.2, math.pi / 2, math.pi - 1e-12, -math.pi + 1e-12, -math.pi, 3.0, -3.1]


def sample_action(cx, cy, normal_yaw, speed, d_extend=0.05, height=0.02) -> PokeAction:
    n = (math.cos(normal_yaw), math.sin(normal_yaw))
    return PokeAction(contact_point=(cx, cy), normal=n,
                      striking_point=(cx + d_extend * n[0], cy + d_extend * n[1]),
                      speed=speed, height=height)


def sample_plan() -> PokePlan:
    actions = (sample_action(0.30, 0.10, math.pi, 0.3), sample_action(0.52, -0.04, -math.pi / 2, 0.75),
               sample_action(0.61, 0.20, 2.9, 1.0))
    poses = (PlanarPose(0.35, 0.10, 0.0), PlanarPose(0.55, 0.0, math.pi - 1e-9),
             PlanarPose(0.60, 0.25, -math.pi), PlanarPose(0.70, 0.31, -3.0))
    return PokePlan(actions, poses)


def assert_pose_close(actual: PlanarPose, expected: PlanarPose) -> None:
    assert (actual.x, actual.y) == (expected.x, expected.y)
    assert actual.yaw_error_to(expected) == pytest.approx(0.0, abs=1e-12)
    assert -math.pi <= actual.yaw < math.pi


def assert_action_close(actual: PokeAction, expected: PokeAction) -> None:
    assert actual.contact_point == expected.contact_point
    assert actual.striking_point == expected.striking_point
    assert actual.normal == pytest.approx(expected.normal, abs=1e-12)
    assert actual.speed == pytest.approx(expected.speed, rel=1e-12)
    assert actual.height == expected.height


def cdr_round_trip(msg):
    return deserialize_message(serialize_message(msg), type(msg))
