"""Checks of incoming messages against the contract, with reasons a person understands.

Nodes validate every pose they receive before using it; a failed check raises
`ContractError` whose text is meant to go verbatim into a status `reason`.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

from geometry_msgs.msg import PoseStamped, Quaternion

from poke_interfaces_py.domain import PlanarPose, quaternion_yaw
from poke_interfaces_py.names import WORLD_FRAME

NORM_TOLERANCE = 1e-3
"""Largest accepted deviation of a quaternion's norm from 1."""

PLANAR_TOLERANCE = 1e-3
"""Largest accepted roll or pitch (rad) of an orientation that should be yaw-only."""


class ContractError(ValueError):
    """A message breaks the stack's contract; the text says how, in one sentence."""


def check_finite(label: str, values: Iterable[float]) -> None:
    """Raise ContractError('<label> contains NaN or inf') unless every value is finite."""
    if not all(math.isfinite(v) for v in values):
        raise ContractError(f'{label} contains NaN or inf')


def check_frame(frame_id: str, expected: str = WORLD_FRAME, allow_empty: bool = False) -> None:
    """Raise ContractError unless `frame_id` is `expected` (or empty, if allowed)."""
    if frame_id == expected or (allow_empty and not frame_id):
        return
    if not frame_id:
        raise ContractError(f"frame_id is empty; expected '{expected}'")
    raise ContractError(f"frame_id '{frame_id}' is not '{expected}'")


def check_planar_orientation(q: Quaternion, label: str = 'orientation') -> float:
    """Check that `q` is a finite, normalised, yaw-only quaternion; return its yaw."""
    check_finite(label, (q.x, q.y, q.z, q.w))
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > NORM_TOLERANCE:
        raise ContractError(f'{label} quaternion is not normalised (norm {norm:.3g})')
    x, y, z, w = q.x / norm, q.y / norm, q.z / norm, q.w / norm
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    if max(abs(roll), abs(pitch)) > PLANAR_TOLERANCE:
        raise ContractError(
            f'{label} is not planar (roll {roll:.3g} rad, pitch {pitch:.3g} rad); '
            'expected a rotation about z only')
    return quaternion_yaw(x, y, z, w)


def validate_pose_stamped(msg: PoseStamped, expected_frame: str = WORLD_FRAME,
                          allow_empty_frame: bool = False) -> PlanarPose:
    """Return the planar pose of `msg`, or raise ContractError saying what is wrong with it.

    An empty frame_id passes only with `allow_empty_frame` (it is then taken as
    `expected_frame`). Position z is not checked: it is the object's half height by
    convention and carries no planar information.
    """
    p = msg.pose.position
    check_finite('position', (p.x, p.y, p.z))
    yaw = check_planar_orientation(msg.pose.orientation)
    check_frame(msg.header.frame_id, expected_frame, allow_empty_frame)
    return PlanarPose(p.x, p.y, yaw)


def validate_tolerance(value: float, default: float | None = None) -> float | None:
    """Goal tolerance of a plan-poke request: `value` if > 0, else `default` (SPEC §5).

    `default` is the node's parameter; None leaves substituting it to the caller.
    NaN and inf are errors, not "use the default".
    """
    if not math.isfinite(value):
        raise ContractError(f'tolerance {value} is not a finite number of metres')
    return float(value) if value > 0.0 else default
