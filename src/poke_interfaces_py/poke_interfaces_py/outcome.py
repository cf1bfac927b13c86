"""What one poke (or push) did, as the planners' forward model and the arm driver report it.

`PokeOutcome` is the answer of a propagator (a simulated rollout) and of an executed strike;
`Infeasibility` says, as a value, why a poke cannot be made at all (`kind` is for code to
decide on, `reason` for a person to read). A push (`domain.PushAction`) is answered the same
way, with the kinds of its own path and whether the hand kept contact.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

from poke_interfaces_py.domain import PlanarPose


class InfeasibleKind(str, enum.Enum):
    """Why the arm cannot make a poke (or a pick-and-place: the GRASP_ and PLACE_ kinds; a push:
    the PUSH_ kinds, NO_APPROACH and JOINT_VELOCITY_LIMITS)."""

    STRIKING_POINT_UNREACHABLE = 'STRIKING_POINT_UNREACHABLE'
    STRIKING_POINT_COLLISION = 'STRIKING_POINT_COLLISION'
    CONTACT_POINT_UNREACHABLE = 'CONTACT_POINT_UNREACHABLE'
    CONTACT_POINT_COLLISION = 'CONTACT_POINT_COLLISION'
    NO_APPROACH = 'NO_APPROACH'
    STRIKE_PATH_COLLISION = 'STRIKE_PATH_COLLISION'
    JOINT_VELOCITY_LIMITS = 'JOINT_VELOCITY_LIMITS'
    GRASP_TOO_WIDE = 'GRASP_TOO_WIDE'  # the object is wider across the fingers than they open
    GRASP_UNREACHABLE = 'GRASP_UNREACHABLE'
    GRASP_COLLISION = 'GRASP_COLLISION'
    PLACE_UNREACHABLE = 'PLACE_UNREACHABLE'
    # A push's path: the approach point, a waypoint of the push or of the retreat.
    PUSH_START_UNREACHABLE = 'PUSH_START_UNREACHABLE'
    PUSH_START_COLLISION = 'PUSH_START_COLLISION'
    PUSH_PATH_UNREACHABLE = 'PUSH_PATH_UNREACHABLE'
    PUSH_PATH_COLLISION = 'PUSH_PATH_COLLISION'

    @property
    def depends_on_speed(self) -> bool:
        """True if a slower strike of the same poke may be feasible."""
        return self is InfeasibleKind.JOINT_VELOCITY_LIMITS


@dataclass(frozen=True)
class Infeasibility:
    """A poke the arm cannot make: the kind, and a sentence with the detail; for a
    JOINT_VELOCITY_LIMITS refusal, the fastest speed (m/s) at which the poke is feasible."""

    kind: InfeasibleKind
    reason: str
    max_speed: float | None = None


@dataclass(frozen=True)
class PokeOutcome:
    """What one poke did. `ok` means: feasible, no collision, object still usable."""

    final_pose: PlanarPose | None
    sim_time: float = 0.0
    infeasibility: Infeasibility | None = None
    off_table: bool = False
    arm_collision: bool = False
    object_collision: bool = False
    tipped: bool = False
    joint_speed_ratio: float = 0.0
    contact_lost: bool = False  # a push whose hand left the object (or never touched it)

    @classmethod
    def infeasible(cls, infeasibility: Infeasibility) -> PokeOutcome:
        return cls(final_pose=None, infeasibility=infeasibility)

    @property
    def ok(self) -> bool:
        return self.infeasibility is None and not (
            self.off_table or self.arm_collision or self.object_collision or self.tipped
            or self.contact_lost)

    @property
    def fault(self) -> str | None:
        """Why executing this poke must stop the task (object lost, arm hit something), if so.

        Unlike `ok`, an object that merely grazed an obstacle, or that a push lost contact
        with, and came to rest is no fault: the executor replans from where it rests.
        """
        if self.infeasibility is not None:
            return self.infeasibility.reason
        return self._failures(include_grazes=False) or None

    @property
    def reason(self) -> str:
        """One sentence on why the poke is not usable ('' when it is)."""
        if self.infeasibility is not None:
            return self.infeasibility.reason
        return self._failures(include_grazes=True)

    def _failures(self, include_grazes: bool) -> str:
        failures = [(self.off_table, 'the object left the table'),
                    (self.arm_collision, 'the arm touched an obstacle or the table'),
                    (include_grazes and self.object_collision, 'the object touched an obstacle'),
                    (include_grazes and self.contact_lost, 'the hand lost contact with the object'),
                    (self.tipped, 'the object tipped over')]
        return '; '.join(text for flag, text in failures if flag)
