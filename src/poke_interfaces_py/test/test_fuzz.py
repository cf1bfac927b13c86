"""Property-based fuzzing of every input boundary (hypothesis): whatever arrives, a clear
error (ContractError, ScenarioError) or a value that satisfies the contract, never another
exception and never a silently wrong value.

Boundaries: PoseStamped validation (goals, starts, tracked poses), planner/executor/strike
status decoding, the poke-sequence and strike encodings (planner -> executor -> arm driver),
and the scenario loader (arbitrary YAML, and valid scenarios with one value broken).
`pytest --hypothesis-show-statistics` prints how many cases each property ran.
"""
from __future__ import annotations

import copy
import math
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import (
    Point, Pose, PoseStamped, Quaternion, Transform, Twist, Vector3,
)
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from poke_interfaces_py.conversions import (
    POKE_JOINT_NAMES, bool_value, diagnostic_to_status, float_value, int_value,
    poke_sequence_to_actions,
)
from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.names import WORLD_FRAME
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, config_dir, load_scenario
from poke_interfaces_py.strike_interface import msg_to_strike
from poke_interfaces_py.validation import ContractError, validate_pose_stamped

pytestmark = pytest.mark.unit

FUZZ = settings(max_examples=400, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])
"""400 cases per property, the same in every run (derandomized, no example database): CI
stays repeatable; `--hypothesis-seed=N` explores other cases."""

# Every double, NaN, infinities and subnormals included, and the values near the checks.
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True) | \
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e-320, 1e308, 0.7071067811865476])
FRAMES = st.sampled_from([WORLD_FRAME, '', 'map', 'World', ' world', 'world\x00']) | st.text()


def mostly(valid: object, other: st.SearchStrategy) -> st.SearchStrategy:
    """`valid` three times in four, else `other`: most cases get past the first check."""
    return st.one_of(st.just(valid), st.just(valid), st.just(valid), other)


def decoded(decode: Callable[[Any], Any], value: Any,
            refusal: type[Exception] = ContractError) -> Any | None:
    """`decode(value)`, or None if it was refused with a reason; both counted as events."""
    try:
        result = decode(value)
    except refusal as exc:
        assert str(exc), 'a refusal says what is wrong'
        event('refused')
        return None
    event('accepted')
    return result


def quaternions() -> st.SearchStrategy[Quaternion]:
    """Arbitrary quaternions, and yaw-only ones (valid, or nearly) from any angle."""
    arbitrary = st.builds(Quaternion, x=ANY_FLOAT, y=ANY_FLOAT, z=ANY_FLOAT, w=ANY_FLOAT)
    yaw_only = st.builds(lambda yaw, scale: Quaternion(z=scale * math.sin(yaw / 2.0),
                                                       w=scale * math.cos(yaw / 2.0)),
                         st.floats(-10.0, 10.0), st.sampled_from([1.0, 1.0 + 1e-9, 1.1, 0.0]))
    return arbitrary | yaw_only


def pose_stamped(frames: st.SearchStrategy[str] = FRAMES) -> st.SearchStrategy[PoseStamped]:
    return st.builds(
        lambda frame, x, y, z, q: PoseStamped(
            header=Header(frame_id=frame), pose=Pose(position=Point(x=x, y=y, z=z),
                                                     orientation=q)),
        frames, ANY_FLOAT, ANY_FLOAT, ANY_FLOAT, quaternions())


@FUZZ
@given(pose_stamped(mostly(WORLD_FRAME, FRAMES)))
def test_a_pose_is_either_refused_or_a_finite_planar_pose_in_world(msg):
    pose = decoded(validate_pose_stamped, msg)
    if pose is None:
        return
    assert isinstance(pose, PlanarPose)
    assert msg.header.frame_id == WORLD_FRAME
    assert all(math.isfinite(v) for v in (pose.x, pose.y, pose.yaw))
    assert -math.pi - 1e-9 <= pose.yaw <= math.pi + 1e-9
    assert (pose.x, pose.y) == (msg.pose.position.x, msg.pose.position.y)


def key_values() -> st.SearchStrategy[list[KeyValue]]:
    words = st.sampled_from(['result', 'busy', 'request_id', 'pokes_executed', 'reason']) | \
        st.text(max_size=8)
    values = st.sampled_from(['true', 'false', '1', '-1', 'nan', 'inf', '1e400', '0x10', '']) | \
        st.text(max_size=12)
    return st.lists(st.builds(KeyValue, key=words, value=values), max_size=6)


@FUZZ
@given(level=st.sampled_from([bytes([n]) for n in range(4)]) | st.binary(min_size=1, max_size=1),
       name=st.text(), message=st.text(),
       values=key_values(), key=st.sampled_from(['result', 'busy', 'request_id', 'x']))
def test_a_status_decodes_or_is_refused_and_its_values_parse_or_are_refused(
        level, name, message, values, key):
    msg = DiagnosticStatus(level=level, name=name, message=message, values=values)
    try:
        status = diagnostic_to_status(msg)
    except ContractError:
        keys = [kv.key for kv in values]
        assert level[0] > 3 or len(set(keys)) < len(keys)  # the only two reasons to refuse
        event('refused')
        return
    event('accepted')
    assert status.values == {kv.key: kv.value for kv in values}
    for parse, kind in ((float_value, float), (int_value, int), (bool_value, bool)):
        try:
            value = parse(status, key)
        except ContractError:
            continue
        assert isinstance(value, kind)
        if kind is bool:
            assert status.values[key] in ('true', 'false')


def trajectory_points() -> st.SearchStrategy[MultiDOFJointTrajectoryPoint]:
    vectors = st.builds(Vector3, x=ANY_FLOAT, y=ANY_FLOAT, z=ANY_FLOAT)
    transforms = st.builds(Transform, translation=vectors, rotation=quaternions())
    twists = st.builds(Twist, linear=vectors, angular=vectors)
    return st.builds(MultiDOFJointTrajectoryPoint,
                     transforms=st.lists(transforms, max_size=3),
                     velocities=st.lists(twists, max_size=3))


def consistent_points() -> st.SearchStrategy[MultiDOFJointTrajectoryPoint]:
    """Points whose two transforms and velocities agree, as the encoding writes them."""
    def point(x: float, y: float, z: float, yaw: float, speed: float) -> \
            MultiDOFJointTrajectoryPoint:
        rotation = Quaternion(z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))
        velocity = Twist(linear=Vector3(x=speed * math.cos(yaw), y=speed * math.sin(yaw)))
        return MultiDOFJointTrajectoryPoint(
            transforms=[Transform(translation=Vector3(x=x - 0.03 * math.cos(yaw),
                                                      y=y - 0.03 * math.sin(yaw), z=z),
                                  rotation=rotation),
                        Transform(translation=Vector3(x=x, y=y, z=z), rotation=rotation)],
            velocities=[velocity, velocity])
    finite = st.floats(-10.0, 10.0)
    return st.builds(point, finite, finite, finite, st.floats(-4.0, 4.0),
                     st.floats(0.0, 3.0) | ANY_FLOAT)


def trajectories() -> st.SearchStrategy[MultiDOFJointTrajectory]:
    names = mostly(list(POKE_JOINT_NAMES), st.lists(st.text(max_size=10), max_size=3))
    return st.builds(
        lambda frame, stamp, joint_names, points: MultiDOFJointTrajectory(
            header=Header(frame_id=frame, stamp=Time(sec=stamp[0], nanosec=stamp[1])),
            joint_names=joint_names, points=points),
        mostly(WORLD_FRAME, FRAMES),
        st.tuples(st.integers(-2**31, 2**31 - 1), st.integers(0, 999_999_999)),
        names, st.lists(consistent_points() | consistent_points() | trajectory_points(),
                        max_size=3))


def assert_usable(action: PokeAction) -> None:
    values = (*action.contact_point, *action.striking_point, *action.normal, action.speed,
              action.height)
    assert all(math.isfinite(v) for v in values)
    assert action.speed > 0.0
    assert math.hypot(*action.normal) == pytest.approx(1.0)


@FUZZ
@given(trajectories())
def test_a_poke_sequence_decodes_to_usable_pokes_or_is_refused(msg):
    actions = decoded(poke_sequence_to_actions, msg)
    if actions is None:
        return
    event(f'{len(actions)} pokes')
    assert msg.header.frame_id == WORLD_FRAME and len(actions) == len(msg.points)
    for action in actions:
        assert_usable(action)


@FUZZ
@given(trajectories())
def test_a_strike_command_is_one_usable_poke_with_its_stamp_or_is_refused(msg):
    strike = decoded(msg_to_strike, msg)
    if strike is None:
        return
    strike_id, action = strike
    assert len(msg.points) == 1
    assert strike_id == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    assert_usable(action)


# --- the scenario loader ------------------------------------------------------------------

YAML_SCALARS = st.none() | st.booleans() | st.integers() | ANY_FLOAT | st.text(max_size=10)
YAML_VALUES = st.recursive(
    YAML_SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                max_size=4),
    max_leaves=12)
S1 = yaml.safe_load((config_dir() / 's1.yaml').read_text())


def _paths(value: object, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value inside a YAML document (dict keys and list indices)."""
    paths = [prefix] if prefix else []
    if isinstance(value, dict):
        for key, item in value.items():
            paths += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            paths += _paths(item, (*prefix, index))
    return paths


S1_PATHS = _paths(S1)


@st.composite
def broken_scenarios(draw: st.DrawFn) -> object:
    """s1 with one value anywhere replaced (or removed), or any YAML document at all."""
    if draw(st.booleans()):
        return draw(YAML_VALUES)
    document = copy.deepcopy(S1)
    path = draw(st.sampled_from(S1_PATHS))
    parent = document
    for step in path[:-1]:
        parent = parent[step]
    if isinstance(parent, dict) and draw(st.booleans()):
        del parent[path[-1]]
    else:
        parent[path[-1]] = draw(YAML_VALUES)
    return document


LOADER_DIR = Path(tempfile.mkdtemp(prefix='scenario-fuzz-'))


@FUZZ
@given(broken_scenarios())
def test_a_scenario_file_loads_as_a_valid_scenario_or_is_refused_with_a_reason(document):
    path = LOADER_DIR / 'fuzzed.yaml'
    path.write_text(yaml.safe_dump(document, allow_unicode=True))
    scenario = decoded(load_scenario, path, ScenarioError)
    if scenario is None:
        return
    assert isinstance(scenario, Scenario)
    table, obj = scenario.table, scenario.object
    assert table.x_min < table.x_max and table.y_min < table.y_max
    assert obj.mass > 0.0 and obj.friction > 0.0 and all(s > 0.0 for s in obj.size)
    assert scenario.goal.tolerance > 0.0
    assert all(math.isfinite(v) for v in (obj.start.x, obj.start.y, obj.start.yaw,
                                           *scenario.goal.position))
