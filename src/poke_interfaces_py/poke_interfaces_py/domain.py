"""Pure-Python domain types of the poke stack: planar poses, poke actions, plans, status words.

These types carry no ROS dependency so that the planning and simulation libraries can use
them directly; `poke_interfaces_py.conversions` maps them to and from standard messages.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

Vec2 = tuple[float, float]


def wrap_angle(angle: float) -> float:
    """Return `angle` wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about z, ZYX convention) of the quaternion (x, y, z, w), in [-pi, pi).

    Uses atan2(2(wz + xy), w² + x² - y² - z²), which equals the textbook
    atan2(2(wz + xy), 1 - 2(y² + z²)) for unit quaternions but does not depend on the
    quaternion's scale, and which stays accurate near yaw = ±pi (unlike 2·acos(w)).
    """
    yaw = math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)
    return yaw if yaw < math.pi else -math.pi


@dataclass(frozen=True)
class PlanarPose:
    """An object configuration (x, y, yaw) in frame `world`: metres and radians."""

    x: float
    y: float
    yaw: float

    def position(self) -> Vec2:
        return (self.x, self.y)

    def distance_to(self, other: PlanarPose) -> float:
        """Euclidean distance between the two positions, in metres."""
        return math.hypot(self.x - other.x, self.y - other.y)

    def yaw_error_to(self, other: PlanarPose) -> float:
        """Absolute yaw difference in [0, pi]."""
        return abs(wrap_angle(self.yaw - other.yaw))


@dataclass(frozen=True)
class PokeAction:
    """One poke: where the end effector strikes the object and how fast.

    `contact_point` lies on the object's contour, `normal` is the contour's outward unit
    normal there, `striking_point` = contact_point + d_extend * normal is where the strike
    starts, and the end effector moves along `direction` = -normal at `speed` (m/s).
    `height` is the strike height in world z (metres).
    """

    contact_point: Vec2
    normal: Vec2
    striking_point: Vec2
    speed: float
    height: float = 0.0

    @property
    def direction(self) -> Vec2:
        """Unit strike direction, pointing into the object."""
        return (-self.normal[0], -self.normal[1])

    @property
    def direction_yaw(self) -> float:
        """Yaw of the strike direction in world frame."""
        return math.atan2(-self.normal[1], -self.normal[0])


@dataclass(frozen=True)
class PickPlaceAction:
    """One pick-and-place (the pick-and-place baseline's only action): grasp the object
    resting at `grasp_pose` from above, the hand pointing down at `grasp_yaw` (world) with
    the fingers closing across the object; lift it until its bottom is `lift_height` (m)
    above the table; carry it and set it down at `place_pose`; release it."""

    grasp_pose: PlanarPose
    grasp_yaw: float
    place_pose: PlanarPose
    lift_height: float

    @property
    def place_hand_yaw(self) -> float:
        """The hand's yaw at the place: the object turns with the hand that holds it."""
        return wrap_angle(self.grasp_yaw + self.place_pose.yaw - self.grasp_pose.yaw)


@dataclass(frozen=True)
class PushAction:
    """One quasi-static push: the hand keeps contact with the object all along.

    The hand comes down at `approach_point` (outside the contour, behind `contact_point`
    along `direction`), moves along the unit `direction` (into the object) at `speed` (m/s)
    until it is `distance` (m) past `contact_point`, and backs away; the object stops with
    the hand. `height` is the hand's height in world z (metres).
    """

    contact_point: Vec2
    direction: Vec2
    approach_point: Vec2
    distance: float
    speed: float
    height: float = 0.0

    @property
    def direction_yaw(self) -> float:
        """Yaw of the push direction in world frame."""
        return math.atan2(self.direction[1], self.direction[0])

    @property
    def end_point(self) -> Vec2:
        """Where the hand stops: `distance` past the contact point along the push."""
        return (self.contact_point[0] + self.distance * self.direction[0],
                self.contact_point[1] + self.distance * self.direction[1])


Action = PokeAction | PushAction | PickPlaceAction
"""What a plan's steps are: pokes, or the push baseline's pushes, or the pick-and-place
baseline's pick-and-place."""


@dataclass(frozen=True)
class PokePlan:
    """A poke plan: `poses` = [start, pose after poke 1, ..., pose after poke N]; its actions
    are pokes (every planner the ROS nodes serve), pushes (the push baseline) or one
    PickPlaceAction (a pick-and-place plan: [start, pose after it])."""

    actions: tuple[Action, ...]
    poses: tuple[PlanarPose, ...]

    def __post_init__(self) -> None:
        if len(self.poses) != len(self.actions) + 1:
            raise ValueError(
                f'a plan with {len(self.actions)} pokes needs {len(self.actions) + 1} poses, '
                f'got {len(self.poses)}')

    @property
    def start(self) -> PlanarPose:
        return self.poses[0]

    @property
    def num_pokes(self) -> int:
        return len(self.actions)


class PlanResult(str, enum.Enum):
    """Outcome of one plan-poke request (`result` on /poke_planner/status)."""

    SUCCESS = 'SUCCESS'
    INVALID_REQUEST = 'INVALID_REQUEST'
    INVALID_START = 'INVALID_START'
    INVALID_GOAL = 'INVALID_GOAL'
    TIMEOUT = 'TIMEOUT'
    NO_PLAN = 'NO_PLAN'


class ExecutorState(str, enum.Enum):
    """State of the executor's current goal (`message` on /poke_executor/status)."""

    IDLE = 'IDLE'
    PLANNING = 'PLANNING'
    EXECUTING = 'EXECUTING'
    REPLANNING = 'REPLANNING'
    SUCCEEDED = 'SUCCEEDED'
    FAILED = 'FAILED'
    CANCELED = 'CANCELED'

    @property
    def is_terminal(self) -> bool:
        return self in (ExecutorState.SUCCEEDED, ExecutorState.FAILED, ExecutorState.CANCELED)


class FailureCause(str, enum.Enum):
    """Why a goal ended FAILED (`failure` on /poke_executor/status), for code and benchmarks
    to count by; the status's `reason` says it in words."""

    OUT_OF_REACH = 'OUT_OF_REACH'  # the object rests where no poke of robot 1 can move it
    NO_PLAN = 'NO_PLAN'  # the planner found no plan (or refused the request)
    STRIKE = 'STRIKE'  # the arm driver failed a strike (arm collision, object off the table)
    REPLAN_LIMIT = 'REPLAN_LIMIT'  # more replans were needed than max_replans allows
    MISSED_GOAL = 'MISSED_GOAL'  # an open-loop plan (a pick-and-place) ended outside the goal
    TIMEOUT = 'TIMEOUT'  # the goal, a plan or a strike took longer than allowed
    DRIVER = 'DRIVER'  # the arm driver went silent
    PLANNER = 'PLANNER'  # the planner went away (its service or its health beat) mid-request
    INVALID_GOAL = 'INVALID_GOAL'  # the goal message broke the contract
    INTERNAL = 'INTERNAL'  # anything else: an unusable message, a missing parameter, a bug


class StrikeState(str, enum.Enum):
    """Progress of one strike on the executor <-> arm seam (see `strike_interface`)."""

    ACCEPTED = 'ACCEPTED'
    MOVING = 'MOVING'
    STRIKING = 'STRIKING'
    RETRACTING = 'RETRACTING'
    DONE = 'DONE'
    REFUSED = 'REFUSED'
    FAILED = 'FAILED'

    @property
    def is_terminal(self) -> bool:
        return self in (StrikeState.DONE, StrikeState.REFUSED, StrikeState.FAILED)


class Level(enum.IntEnum):
    """Severity, numerically equal to diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class Status:
    """A status report: `message` is a word from a fixed vocabulary, `values` key/values."""

    name: str
    message: str
    level: Level = Level.OK
    values: dict[str, str] = field(default_factory=dict)
