"""The executor's client of the arm driver (the sim bridge, or a real arm's driver).

It speaks the strike seam (`poke_interfaces_py.strike_interface`) and reads the object
tracker: strikes go out on STRIKE_TOPIC with a new, increasing stamp (the strike id, from the
node's clock: `IncreasingStamps`), their statuses come back on STRIKE_STATUS_TOPIC, object
poses on OBJECT_POSE_TOPIC. Every timeout counts on the steady clock (`time.monotonic`), so
a simulated clock that runs fast or stops (`use_sim_time`) changes none of them. Callbacks
record what arrives under the executor node's condition and notify it; `poke` and
`pose_after` run on the goal worker and wait through its `Wait`. `last_heard` tells the
worker when the driver last said anything, so that a silent driver fails the goal.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory

from poke_interfaces_py.conversions import diagnostic_to_status, ns_to_stamp, stamp_to_ns
from poke_interfaces_py.domain import (
    ExecutorState, FailureCause, PlanarPose, PokeAction, Status, StrikeState,
)
from poke_interfaces_py.names import OBJECT_POSE_TOPIC, STRIKE_STATUS_TOPIC, STRIKE_TOPIC
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.stamps import IncreasingStamps
from poke_interfaces_py.strike_interface import (
    StrikeRefusal, final_pose_of, refusal_of, refused_max_speed_of, strike_id_of,
    strike_state_of, strike_to_msg,
)
from poke_interfaces_py.validation import ContractError, validate_pose_stamped
from poke_planner.nodes.goal_wait import GoalEnded, Wait


class PokeRefused(Exception):
    """The arm driver cannot carry out a poke from where the object rests (not busy);
    `max_speed`: the fastest speed at which it could, if the driver says (joint limits)."""

    def __init__(self, reason: str, max_speed: float | None = None) -> None:
        super().__init__(reason)
        self.max_speed = max_speed


@dataclass
class _Strike:
    """The latest strike sent: its id, when, and what the driver answered so far."""

    strike_id: int
    sent: float
    answered: bool = False
    terminal: Status | None = None
    ended: float = 0.0


@dataclass(frozen=True)
class DriverTimeouts:
    """How long the driver may take (s): to answer, to finish a strike, to report rest."""

    driver_timeout_s: float
    strike_timeout_s: float
    rest_wait_s: float


class DriverClient:
    """Strikes and object poses of one node; one strike at a time."""

    def __init__(self, node: Node, group: CallbackGroup, changed: threading.Condition,
                 timeouts: DriverTimeouts) -> None:
        self._node = node
        self._changed = changed  # guards the fields below; notified on news
        self.timeouts = timeouts  # the executor replaces them between goals
        self._pose: PoseStamped | None = None
        self._pose_time = -float('inf')
        self.last_heard = -float('inf')
        """Monotonic time of the driver's latest object pose or strike status."""
        self._strike: _Strike | None = None
        self._strike_ids = IncreasingStamps()
        self._strike_pub = node.create_publisher(MultiDOFJointTrajectory, STRIKE_TOPIC,
                                                 qos_for(STRIKE_TOPIC))
        node.create_subscription(PoseStamped, OBJECT_POSE_TOPIC, self._on_object_pose,
                                 qos_for(OBJECT_POSE_TOPIC), callback_group=group)
        self._status_sub = node.create_subscription(
            DiagnosticStatus, STRIKE_STATUS_TOPIC, self._on_strike_status,
            qos_for(STRIKE_STATUS_TOPIC), callback_group=group)

    # --- callbacks ------------------------------------------------------------------------
    def _on_object_pose(self, msg: PoseStamped) -> None:
        try:
            validate_pose_stamped(msg)
        except ContractError as exc:
            self._node.get_logger().warning(f'ignoring an object pose: {exc}',
                                            throttle_duration_sec=5.0)
            return
        with self._changed:
            self._pose, self._pose_time = msg, time.monotonic()
            self.last_heard = self._pose_time
            self._changed.notify_all()

    def _on_strike_status(self, msg: DiagnosticStatus) -> None:
        try:
            status = diagnostic_to_status(msg)
            strike_id, state = strike_id_of(status), strike_state_of(status)
        except ContractError as exc:
            self._node.get_logger().warning(f'ignoring a strike status: {exc}')
            return
        with self._changed:
            self.last_heard = time.monotonic()
            strike = self._strike
            if strike is not None and strike.strike_id == strike_id and strike.terminal is None:
                strike.answered = True
                if state.is_terminal:
                    strike.terminal, strike.ended = status, self.last_heard
            self._changed.notify_all()

    # --- on the goal worker ---------------------------------------------------------------
    @property
    def object_height(self) -> float:
        """z of the latest tracked object pose (the object's half height)."""
        return self._pose.pose.position.z

    def start_pose(self, wait: Wait) -> PlanarPose:
        """The object pose to plan from, once an earlier goal's strike has ended."""
        strike = self._strike
        if strike is not None and strike.terminal is None:
            self._await_strike_end(strike, wait)
        # Stamped after now: a pose published before (say) a reset of the world, but
        # delivered late, must not be planned from.
        return self.pose_after(time.monotonic(), wait,
                               published_after_ns=self._node.get_clock().now().nanoseconds)

    def poke(self, action: PokeAction, label: str, wait: Wait) -> PlanarPose:
        """Send `action`; the object's resting pose after DONE. PokeRefused if the driver
        refuses it (other than busy), GoalEnded if it fails or is busy."""
        t = self.timeouts
        wait(lambda: (self._strike_pub.get_subscription_count() > 0
                      and self._status_sub.get_publisher_count() > 0) or None,
             time.monotonic() + t.driver_timeout_s,
             f'the arm driver is not connected: nothing subscribes to {STRIKE_TOPIC} '
             f'or publishes on {STRIKE_STATUS_TOPIC}')
        strike = _Strike(self._strike_ids.stamp(self._node.get_clock().now().nanoseconds),
                         time.monotonic())
        with self._changed:
            self._strike = strike
        self._strike_pub.publish(strike_to_msg(action, ns_to_stamp(strike.strike_id)))
        wait(lambda: strike.answered or None, strike.sent + t.driver_timeout_s,
             f'the arm driver is not answering: {label} (strike {strike.strike_id}) '
             f'was neither accepted nor refused within {t.driver_timeout_s:g} s')
        status = self._await_strike_end(strike, wait)
        reason = status.values.get('reason', '')
        state = strike_state_of(status)
        if state is StrikeState.REFUSED and self._refusal(status) is not StrikeRefusal.BUSY:
            raise PokeRefused(reason, self._max_speed(status))
        if state is not StrikeState.DONE:
            verb = 'refused' if state is StrikeState.REFUSED else 'failed'
            raise GoalEnded(ExecutorState.FAILED, f'the arm driver {verb} {label}: {reason}',
                            FailureCause.STRIKE)
        try:
            resting = final_pose_of(status)
        except ContractError as exc:
            raise GoalEnded(ExecutorState.FAILED,
                            f'the arm driver reported an unusable pose after {label}: {exc}'
                            ) from None
        return resting if resting is not None else \
            self.pose_after(strike.ended + t.rest_wait_s, wait)

    def forget_strike(self) -> None:
        """A failed goal's strike is not waited for: it ended, or its driver is gone."""
        with self._changed:
            self._strike = None

    def pose_after(self, after: float, wait: Wait, published_after_ns: int = 0) -> PlanarPose:
        """The first object pose received at or after monotonic time `after` (and stamped
        at or after `published_after_ns` of the node's clock, unless that clock has gone back
        since: a restarted simulator's /clock starts its stamps over)."""
        limit = self.timeouts.driver_timeout_s

        def fresh() -> PoseStamped | None:
            if self._pose is None or self._pose_time < after:
                return None
            restarted = self._node.get_clock().now().nanoseconds < published_after_ns
            return self._pose if restarted or \
                stamp_to_ns(self._pose.header.stamp) >= published_after_ns else None

        msg = wait(fresh, max(after, time.monotonic()) + limit,
                   f'no object pose on {OBJECT_POSE_TOPIC} for {limit:g} s: the arm '
                   'driver (sim bridge) is not publishing')
        return validate_pose_stamped(msg)

    def _await_strike_end(self, strike: _Strike, wait: Wait) -> Status:
        """The terminal status of `strike`, within strike_timeout_s of sending it."""
        limit = self.timeouts.strike_timeout_s
        return wait(lambda: strike.terminal, strike.sent + limit,
                    f'the arm driver did not finish strike {strike.strike_id} within '
                    f'{limit:g} s')

    @staticmethod
    def _max_speed(status: Status) -> float | None:
        """The fastest feasible speed a REFUSED status gives (None if none, or unusable)."""
        try:
            return refused_max_speed_of(status)
        except ContractError:
            return None

    @staticmethod
    def _refusal(status: Status) -> StrikeRefusal | None:
        """The refusal word of a REFUSED status (None from a driver that gives none)."""
        try:
            return refusal_of(status)
        except ContractError:
            return None
