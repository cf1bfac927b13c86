"""Domain types <-> standard ROS messages: the wire encoding of the poke stack.

The encodings below are the contract between the planner, the executor, the arm driver and
anyone reading a bag; every `*_to_*` function has an inverse here that round-trips it.

Planar poses (geometry_msgs/PoseStamped): frame `world`, position (x, y, z) with z = the
object's half height, orientation = the yaw-only quaternion (0, 0, sin(yaw/2), cos(yaw/2)).
Decoding takes x, y and the quaternion's yaw and does not validate; use
`validation.validate_pose_stamped` on untrusted input.

Plans (nav_msgs/Path on /poke_planner/path): header = (stamp, 'world'); `poses` =
[start, pose after poke 1, ..., pose after poke N], each with the path's header.

Poke sequences (trajectory_msgs/MultiDOFJointTrajectory on /poke_planner/poke_sequence,
published with the same header.stamp as the path):
- header.frame_id = 'world'; joint_names = ['striking_point', 'contact_point'];
- points[k] is poke k (k = 0 .. N-1), one MultiDOFJointTrajectoryPoint each:
  - transforms[0].translation = (striking_point x, striking_point y, height),
  - transforms[1].translation = (contact_point x, contact_point y, height),
  - transforms[0].rotation = transforms[1].rotation = yaw-only quaternion of the strike
    direction (PokeAction.direction_yaw, the direction the end effector moves in),
  - velocities[0].linear = velocities[1].linear = speed * (cos yaw, sin yaw, 0), angular 0,
  - accelerations = [],
  - time_from_start = k + 1 seconds: an ordinal, not a timing promise.
Decoding gives normal = -(cos yaw, sin yaw) with yaw from transforms[0].rotation,
speed = |velocities[0].linear| and height = transforms[1].translation.z. It raises
ContractError for a frame other than 'world', other joint_names, a point without exactly two
transforms and two velocities, NaN or inf, a rotation that is not a normalised yaw-only
quaternion, a zero speed, and for the two copies of a point disagreeing (rotations by more
than 1e-3 rad, velocities or heights by more than 1e-6) or a velocity not along the rotation.

Status reports (diagnostic_msgs/DiagnosticStatus): name = the stream's name, message = a word
of its vocabulary, level = the Level as the message's single byte, values = KeyValue pairs
in insertion order. Numbers in values are decimal text that `float()`/`int()` read back
exactly: floats as repr(), integers as int().
"""
from __future__ import annotations

import enum
import math
import numbers
from collections.abc import Iterable, Mapping

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import (
    Point, Pose, PoseStamped, Quaternion, Transform, Twist, Vector3,
)
from nav_msgs.msg import Path
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from poke_interfaces_py.domain import (
    ExecutorState, Level, PlanarPose, PlanResult, PokeAction, PokePlan, Status,
    quaternion_yaw, wrap_angle,
)
from poke_interfaces_py.names import (
    EXECUTOR_STATUS_NAME, PLANNER_STATUS_NAME, WORLD_FRAME,
)
from poke_interfaces_py.validation import (
    ContractError, check_finite, check_frame, check_planar_orientation,
)

POKE_JOINT_NAMES = ('striking_point', 'contact_point')
"""joint_names of a poke sequence, in transform order."""

# How far the striking and contact copies of a point's rotation (rad), height (m) and
# velocity (m/s), and the velocity's direction (rad), may stray from the encoding.
_ANGLE_TOLERANCE = 1e-3
_COPY_TOLERANCE = 1e-6
_NS_PER_S = 1_000_000_000


# --- time ---------------------------------------------------------------------------------

def stamp_to_ns(stamp: Time) -> int:
    """A builtin_interfaces/Time as integer nanoseconds."""
    return stamp.sec * _NS_PER_S + stamp.nanosec


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds (>= 0) as a builtin_interfaces/Time; inverse of `stamp_to_ns`."""
    if ns < 0:
        raise ValueError(f'a stamp cannot be negative ({ns} ns)')
    sec, nanosec = divmod(int(ns), _NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def _header(stamp: Time, frame_id: str = WORLD_FRAME) -> Header:
    # A fresh Time per message: messages sharing one stamp object would alias each other.
    return Header(stamp=Time(sec=stamp.sec, nanosec=stamp.nanosec), frame_id=frame_id)


# --- poses --------------------------------------------------------------------------------

def yaw_to_quaternion(yaw: float) -> Quaternion:
    """The unit quaternion of a rotation by `yaw` about z."""
    half = 0.5 * yaw
    return Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw of `q` in [-pi, pi) (its z-rotation; exact for yaw-only quaternions)."""
    return quaternion_yaw(q.x, q.y, q.z, q.w)


def planar_pose_to_pose_stamped(pose: PlanarPose, stamp: Time, z: float,
                                frame_id: str = WORLD_FRAME) -> PoseStamped:
    """`pose` at height `z` (the object's half height) as a PoseStamped."""
    return PoseStamped(header=_header(stamp, frame_id),
                       pose=Pose(position=Point(x=float(pose.x), y=float(pose.y), z=float(z)),
                                 orientation=yaw_to_quaternion(pose.yaw)))


def pose_stamped_to_planar_pose(msg: PoseStamped) -> PlanarPose:
    """x, y and yaw of `msg`, without validation (see `validation.validate_pose_stamped`)."""
    p = msg.pose.position
    return PlanarPose(p.x, p.y, quaternion_to_yaw(msg.pose.orientation))


def plan_to_path(plan: PokePlan, stamp: Time, z: float) -> Path:
    """The plan's poses [start, after poke 1, ...] as a Path in `world` at height `z`."""
    return Path(header=_header(stamp),
                poses=[planar_pose_to_pose_stamped(p, stamp, z) for p in plan.poses])


def path_to_poses(path: Path) -> tuple[PlanarPose, ...]:
    """The planar poses of a Path, in order."""
    return tuple(pose_stamped_to_planar_pose(p) for p in path.poses)


# --- poke sequences -----------------------------------------------------------------------

def actions_to_trajectory(actions: Iterable[PokeAction], stamp: Time) -> MultiDOFJointTrajectory:
    """Pokes as a MultiDOFJointTrajectory, one point per poke (encoding: module docstring)."""
    return MultiDOFJointTrajectory(
        header=_header(stamp),
        joint_names=list(POKE_JOINT_NAMES),
        points=[_encode_poke(k, a) for k, a in enumerate(actions)])


def plan_to_poke_sequence(plan: PokePlan, stamp: Time) -> MultiDOFJointTrajectory:
    """The plan's pokes for /poke_planner/poke_sequence; use the stamp of its Path."""
    return actions_to_trajectory(plan.actions, stamp)


def poke_sequence_to_actions(msg: MultiDOFJointTrajectory) -> tuple[PokeAction, ...]:
    """Decode a poke sequence; ContractError if it does not follow the encoding."""
    check_frame(msg.header.frame_id)
    if tuple(msg.joint_names) != POKE_JOINT_NAMES:
        raise ContractError(
            f'joint_names {list(msg.joint_names)} are not {list(POKE_JOINT_NAMES)}')
    return tuple(_decode_poke(k, point) for k, point in enumerate(msg.points))


def _encode_poke(k: int, action: PokeAction) -> MultiDOFJointTrajectoryPoint:
    yaw = action.direction_yaw
    speed = float(action.speed)
    return MultiDOFJointTrajectoryPoint(
        transforms=[Transform(translation=Vector3(x=float(px), y=float(py),
                                                  z=float(action.height)),
                              rotation=yaw_to_quaternion(yaw))
                    for px, py in (action.striking_point, action.contact_point)],
        velocities=[Twist(linear=Vector3(x=speed * math.cos(yaw), y=speed * math.sin(yaw)))
                    for _ in POKE_JOINT_NAMES],
        time_from_start=Duration(sec=k + 1))


def _decode_poke(k: int, point: MultiDOFJointTrajectoryPoint) -> PokeAction:
    where = f'poke {k}'
    if len(point.transforms) != 2 or len(point.velocities) != 2:
        raise ContractError(f'{where} has {len(point.transforms)} transforms and '
                            f'{len(point.velocities)} velocities; expected 2 of each')
    yaws, heights, velocities = [], [], []
    for name, transform, twist in zip(POKE_JOINT_NAMES, point.transforms, point.velocities):
        t, v = transform.translation, twist.linear
        check_finite(f'{where} {name} position', (t.x, t.y, t.z))
        check_finite(f'{where} {name} velocity', (v.x, v.y, v.z))
        yaws.append(check_planar_orientation(transform.rotation, f'{where} {name} rotation'))
        heights.append(t.z)
        velocities.append((v.x, v.y, v.z))
    if abs(wrap_angle(yaws[1] - yaws[0])) > _ANGLE_TOLERANCE:
        raise ContractError(f'{where} striking and contact rotations differ')
    if abs(heights[1] - heights[0]) > _COPY_TOLERANCE:
        raise ContractError(f'{where} striking and contact heights differ')
    if math.dist(*velocities) > _COPY_TOLERANCE:
        raise ContractError(f'{where} striking and contact velocities differ')
    vx, vy, vz = velocities[0]
    speed = math.hypot(vx, vy, vz)
    if speed <= 0.0:
        raise ContractError(f'{where} has zero speed')
    c, s = math.cos(yaws[0]), math.sin(yaws[0])
    if math.atan2(math.hypot(vz, vx * s - vy * c), vx * c + vy * s) > _ANGLE_TOLERANCE:
        raise ContractError(f'{where} velocity is not along the strike direction')
    striking, contact = (tr.translation for tr in point.transforms)
    return PokeAction(contact_point=(contact.x, contact.y), normal=(-c, -s),
                      striking_point=(striking.x, striking.y), speed=speed,
                      height=contact.z)


# --- status reports -----------------------------------------------------------------------

def format_value(value: object) -> str:
    """A status value as text: enums by value, booleans as 'true'/'false', integers in
    decimal, floats by repr()."""
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    return str(value)


def make_status(name: str, message: str, level: Level, values: Mapping[str, object]) -> Status:
    """A Status whose values are formatted with `format_value`, in the given order."""
    return Status(name=name, message=message, level=level,
                  values={key: format_value(v) for key, v in values.items()})


def status_to_diagnostic(status: Status) -> DiagnosticStatus:
    """`status` as a DiagnosticStatus (level as the message's single byte)."""
    return DiagnosticStatus(
        level=bytes([int(status.level)]), name=status.name, message=status.message,
        values=[KeyValue(key=key, value=value) for key, value in status.values.items()])


def diagnostic_to_status(msg: DiagnosticStatus) -> Status:
    """The Status of a DiagnosticStatus; ContractError for an unknown level or a repeated key."""
    raw = msg.level
    level_number = raw[0] if isinstance(raw, (bytes, bytearray)) else int(raw)
    try:
        level = Level(level_number)
    except ValueError:
        raise ContractError(f'diagnostic level {level_number} is not one of '
                            f'{", ".join(lv.name for lv in Level)}') from None
    values: dict[str, str] = {}
    for kv in msg.values:
        if kv.key in values:
            raise ContractError(f"status value '{kv.key}' appears more than once")
        values[kv.key] = kv.value
    return Status(name=msg.name, message=msg.message, level=level, values=values)


def float_value(status: Status, key: str) -> float:
    """values[key] of `status` as a float; ContractError if missing or not a number."""
    return _parse_value(status, key, float, 'a number')


def int_value(status: Status, key: str) -> int:
    """values[key] of `status` as an int; ContractError if missing or not an integer."""
    return _parse_value(status, key, int, 'an integer')


def bool_value(status: Status, key: str) -> bool:
    """values[key] of `status` as a bool ('true' or 'false'); ContractError otherwise."""
    text = status.values.get(key)
    if text not in ('true', 'false'):
        raise ContractError(f"status '{status.name}' value '{key}' = {text!r} is not "
                            "'true' or 'false'")
    return text == 'true'


def _parse_value(status: Status, key: str, kind: type, noun: str) -> object:
    try:
        text = status.values[key]
    except KeyError:
        raise ContractError(f"status '{status.name}' has no value '{key}'") from None
    try:
        return kind(text)
    except ValueError:
        raise ContractError(
            f"status '{status.name}' value '{key}' = {text!r} is not {noun}") from None


def planner_status(result: PlanResult, reason: str, planning_time_s: float, num_pokes: int,
                   num_nodes: int, **extra: object) -> Status:
    """The /poke_planner/status report of one request: level OK for SUCCESS, else ERROR."""
    result = PlanResult(result)
    values = {'result': result, 'reason': reason, 'planning_time_s': float(planning_time_s),
              'num_pokes': int(num_pokes), 'num_nodes': int(num_nodes), **extra}
    level = Level.OK if result is PlanResult.SUCCESS else Level.ERROR
    return make_status(PLANNER_STATUS_NAME, result.value, level, values)


_EXECUTOR_LEVELS = {ExecutorState.FAILED: Level.ERROR, ExecutorState.CANCELED: Level.WARN}


def executor_status(state: ExecutorState, reason: str, pokes_executed: int, replans: int,
                    planning_time_s: float, execution_time_s: float, position_error_m: float,
                    yaw_error_rad: float, **extra: object) -> Status:
    """The /poke_executor/status report: ERROR when FAILED, WARN when CANCELED, else OK.

    Errors not known yet (no observation so far) are passed as NaN and read back as NaN.
    """
    state = ExecutorState(state)
    values = {'state': state, 'reason': reason, 'pokes_executed': int(pokes_executed),
              'replans': int(replans), 'planning_time_s': float(planning_time_s),
              'execution_time_s': float(execution_time_s),
              'position_error_m': float(position_error_m),
              'yaw_error_rad': float(yaw_error_rad), **extra}
    return make_status(EXECUTOR_STATUS_NAME, state.value, _EXECUTOR_LEVELS.get(state, Level.OK),
                       values)
