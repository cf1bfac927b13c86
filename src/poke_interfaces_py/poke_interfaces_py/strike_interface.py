"""The executor <-> arm driver seam: one strike at a time over two standard-message topics.

The sim bridge implements the driver side; a real arm driver implements the same protocol.

Strike command, executor -> driver, on STRIKE_TOPIC (`/poke_sim/strike`, QoS `COMMAND`):
a trajectory_msgs/MultiDOFJointTrajectory with exactly one point, encoded like a point of
the poke sequence (see `conversions`). header.stamp identifies the strike:
strike_id = stamp in integer nanoseconds (`conversions.stamp_to_ns`); the executor gives
every strike a new, increasing stamp.

Strike status, driver -> executor, on STRIKE_STATUS_TOPIC (`/poke_sim/strike_status`, QoS
`STATUS`): diagnostic_msgs/DiagnosticStatus with name 'poke_strike', message = a StrikeState
value, level OK (WARN for REFUSED, ERROR for FAILED) and values `strike_id`, `state`,
`reason`; a REFUSED status adds `refusal`, a `StrikeRefusal` word that code decides on
(`reason` is for people); a DONE status may add `object_x`, `object_y`, `object_yaw`, the
object's resting pose in `world` if the driver observes it.

What a driver must do for every strike message it receives, publishing each status once:
1. strike_id = stamp_to_ns(msg.header.stamp). Decode with `msg_to_strike`; if that raises
   ContractError, answer REFUSED MALFORMED with the error's text as reason and stop.
2. If a strike is in progress, answer REFUSED BUSY. If strike_id was seen before, answer
   REFUSED DUPLICATE.
3. If the arm cannot reach the striking or the contact point (no collision-free IK), answer
   REFUSED UNREACHABLE; if the strike needs joint velocities beyond the limits, answer
   REFUSED JOINT_VELOCITY_LIMITS, with `max_speed`, the fastest end-effector speed (m/s) at
   which the same strike is feasible, if the driver knows it (the executor may then send it
   again that fast). The reason says so in words, with detail, for example
   'unreachable: no IK solution at the striking point'.
4. Otherwise answer ACCEPTED at once, then MOVING (going to the striking point), STRIKING
   (moving from the striking point through the contact point at the commanded speed),
   RETRACTING (backing away from the object), and DONE when the arm is clear and the object
   has come to rest.
5. On a fault after ACCEPTED (collision, controller error, timeout, emergency stop) answer
   FAILED with a reason instead of the remaining states.
After DONE, REFUSED or FAILED nothing more is published for that strike_id.

The executor subscribes to the status topic before it sends its first strike, waits until
the strike publisher has a subscriber, matches statuses by strike_id and ignores the rest,
and treats a missing ACCEPTED/REFUSED or terminal status within its timeouts as FAILED
('arm driver not answering'), so a silent driver never leaves it stuck.
"""
from __future__ import annotations

import enum
import math

from builtin_interfaces.msg import Time
from trajectory_msgs.msg import MultiDOFJointTrajectory

from poke_interfaces_py.conversions import (
    actions_to_trajectory, float_value, int_value, make_status, poke_sequence_to_actions,
    stamp_to_ns,
)
from poke_interfaces_py.domain import Level, PlanarPose, PokeAction, Status, StrikeState
from poke_interfaces_py.names import STRIKE_FINAL_POSE_KEYS, STRIKE_STATUS_NAME
from poke_interfaces_py.validation import ContractError, check_finite

_STRIKE_LEVELS = {StrikeState.REFUSED: Level.WARN, StrikeState.FAILED: Level.ERROR}


class StrikeRefusal(str, enum.Enum):
    """Why a driver refused a strike (the `refusal` value of a REFUSED status)."""

    MALFORMED = 'MALFORMED'
    BUSY = 'BUSY'
    DUPLICATE = 'DUPLICATE'
    UNREACHABLE = 'UNREACHABLE'
    JOINT_VELOCITY_LIMITS = 'JOINT_VELOCITY_LIMITS'


def strike_to_msg(action: PokeAction, stamp: Time) -> MultiDOFJointTrajectory:
    """The strike command for `action`; `stamp` becomes its strike_id."""
    return actions_to_trajectory((action,), stamp)


def msg_to_strike(msg: MultiDOFJointTrajectory) -> tuple[int, PokeAction]:
    """(strike_id, action) of a strike command; ContractError if it is malformed."""
    actions = poke_sequence_to_actions(msg)
    if len(actions) != 1:
        raise ContractError(f'a strike carries exactly one poke, this one {len(actions)}')
    return stamp_to_ns(msg.header.stamp), actions[0]


def strike_status(strike_id: int, state: StrikeState, reason: str,
                  final_pose: PlanarPose | None = None, **extra: object) -> Status:
    """A strike status report; `final_pose` adds the object's resting pose (DONE only)."""
    state = StrikeState(state)
    values: dict[str, object] = {'strike_id': int(strike_id), 'state': state, 'reason': reason}
    if final_pose is not None:
        values.update(zip(STRIKE_FINAL_POSE_KEYS,
                          (float(final_pose.x), float(final_pose.y), float(final_pose.yaw))))
    values.update(extra)
    return make_status(STRIKE_STATUS_NAME, state.value, _STRIKE_LEVELS.get(state, Level.OK),
                       values)


def refused_status(strike_id: int, refusal: StrikeRefusal, reason: str,
                   max_speed: float | None = None) -> Status:
    """The REFUSED status of a strike, with its `refusal` word and a reason for people, and
    for a JOINT_VELOCITY_LIMITS refusal the fastest feasible speed if known."""
    extra = {} if max_speed is None else {'max_speed': float(max_speed)}
    return strike_status(strike_id, StrikeState.REFUSED, reason,
                         refusal=StrikeRefusal(refusal), **extra)


def _check_strike_status(status: Status) -> None:
    if status.name != STRIKE_STATUS_NAME:
        raise ContractError(f"status '{status.name}' is not a '{STRIKE_STATUS_NAME}' status")


def strike_id_of(status: Status) -> int:
    """The strike_id a strike status answers; ContractError if it has none."""
    _check_strike_status(status)
    return int_value(status, 'strike_id')


def strike_state_of(status: Status) -> StrikeState:
    """The StrikeState of a strike status; ContractError for a word outside the vocabulary."""
    _check_strike_status(status)
    try:
        return StrikeState(status.message)
    except ValueError:
        raise ContractError(f"'{status.message}' is not a strike state") from None


def refused_max_speed_of(status: Status) -> float | None:
    """The fastest feasible speed (m/s) a REFUSED JOINT_VELOCITY_LIMITS status gives, None if
    it gives none; ContractError if it is not a positive finite number."""
    _check_strike_status(status)
    if 'max_speed' not in status.values:
        return None
    value = float_value(status, 'max_speed')
    if not (math.isfinite(value) and value > 0.0):
        raise ContractError(f'max_speed {value!r} of a REFUSED strike status is not a positive '
                            'number')
    return value


def refusal_of(status: Status) -> StrikeRefusal:
    """Why a REFUSED strike status refused; ContractError if it does not say, in the vocabulary."""
    _check_strike_status(status)
    word = status.values.get('refusal')
    try:
        return StrikeRefusal(word)
    except ValueError:
        raise ContractError(f"refusal {word!r} of a REFUSED strike status is not one of "
                            f"{', '.join(r.value for r in StrikeRefusal)}") from None


def final_pose_of(status: Status) -> PlanarPose | None:
    """The resting pose a DONE status reports, or None if it reports none."""
    _check_strike_status(status)
    if not any(key in status.values for key in STRIKE_FINAL_POSE_KEYS):
        return None
    x, y, yaw = (float_value(status, key) for key in STRIKE_FINAL_POSE_KEYS)
    check_finite('final object pose', (x, y, yaw))
    return PlanarPose(x, y, yaw)
