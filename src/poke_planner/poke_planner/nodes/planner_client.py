"""The executor's client of planner_node: one plan request at a time, answered as a plan.

It asks /poke_planner/plan_poke with an explicit start, then takes the pokes from the
latched poke sequence whose header.stamp is the answer's. Through the planner node's
parameter services it also reads the node's `scenario` and sets the object model it plans
with (`object_friction`, `object_mass`, SPEC §5). An answer without a plan ends
the goal FAILED with the reason the planner published on /poke_planner/status; a refusal
because the planner is busy (`busy` value of its status) is asked again until
`planner_timeout_s`. Callbacks record what arrives under the executor node's condition and
notify it; `request_plan` runs on the goal worker and waits through the worker's `Wait`.
"""
from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.task import Future
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from poke_interfaces_py.conversions import (
    bool_value, diagnostic_to_status, poke_sequence_to_actions, stamp_to_ns,
)
from poke_interfaces_py.domain import ExecutorState, FailureCause, PlanResult, PokePlan, Status
from poke_interfaces_py.names import (
    DIAGNOSTICS_TOPIC, PLAN_POKE_SERVICE, PLANNER_CANCEL_SERVICE, PLANNER_IDLE,
    PLANNER_POKE_SEQUENCE_TOPIC, PLANNER_STATUS_TOPIC,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.validation import ContractError, validate_pose_stamped
from poke_planner.nodes.goal_wait import GoalEnded, Wait

DELIVERY_WAIT_S = 2.0
"""How long a message published just before the planner's answer (its poke sequence, its
status) may take to arrive after the answer."""

BUSY_RETRY_S = 0.5
"""Longest pause before asking a planner that was busy with another request again (it is
asked at once when its health says idle)."""

LOST_AFTER_S = 2.0
"""A request still unanswered while the planner's health has said idle this long never
reached it (sent just as a restarted planner came up, before DDS matched its service with
this client, the request goes to the old one's endpoint): it is sent again. The planner
says idle only after it has sent its answer, which arrives within milliseconds."""

PARAMETER_RETRY_S = 1.0
"""A parameter request unanswered for this long is sent again (get and set are idempotent),
for the same reason as LOST_AFTER_S."""

SEQUENCE_MEMORY = 8
"""Poke sequences kept by stamp, to match the planner's answers with."""


class PlannerClient:
    """plan_poke requests of one node, with the poke sequences and statuses that explain them."""

    def __init__(self, node: Node, group: CallbackGroup, changed: threading.Condition,
                 planner_node: str, silence_s: float) -> None:
        self._node = node
        self._planner_node = planner_node
        self.silence_s = silence_s  # the executor replaces it between goals
        self._heard: float | None = None  # last health of the planner on /diagnostics
        self._idle_since: float | None = None  # since when its health says idle
        self._parameters = AsyncParameterClient(node, planner_node, callback_group=group)
        self._changed = changed  # guards the fields below; notified on news
        self._sequences: collections.OrderedDict[int, MultiDOFJointTrajectory] = \
            collections.OrderedDict()
        self._statuses: collections.deque[tuple[float, Status]] = collections.deque(maxlen=32)
        node.create_subscription(MultiDOFJointTrajectory, PLANNER_POKE_SEQUENCE_TOPIC,
                                 self._on_poke_sequence, qos_for(PLANNER_POKE_SEQUENCE_TOPIC),
                                 callback_group=group)
        node.create_subscription(DiagnosticStatus, PLANNER_STATUS_TOPIC, self._on_status,
                                 qos_for(PLANNER_STATUS_TOPIC), callback_group=group)
        node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics,
                                 qos_for(DIAGNOSTICS_TOPIC), callback_group=group)
        self._client = node.create_client(GetPlan, PLAN_POKE_SERVICE, callback_group=group)
        self._cancel_client = node.create_client(Trigger, PLANNER_CANCEL_SERVICE,
                                                 callback_group=group)

    # --- callbacks ------------------------------------------------------------------------
    def _on_poke_sequence(self, msg: MultiDOFJointTrajectory) -> None:
        with self._changed:
            self._sequences[stamp_to_ns(msg.header.stamp)] = msg
            while len(self._sequences) > SEQUENCE_MEMORY:
                self._sequences.popitem(last=False)
            self._changed.notify_all()

    def _on_status(self, msg: DiagnosticStatus) -> None:
        try:
            status = diagnostic_to_status(msg)
        except ContractError as exc:
            self._node.get_logger().warning(f'ignoring a planner status: {exc}')
            return
        with self._changed:
            self._statuses.append((time.monotonic(), status))
            self._changed.notify_all()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == self._planner_node:
                with self._changed:
                    self._heard = now = time.monotonic()
                    if status.message != PLANNER_IDLE:
                        self._idle_since = None
                    elif self._idle_since is None:
                        self._idle_since = now
                    self._changed.notify_all()

    def _notify(self, *_: object) -> None:
        with self._changed:
            self._changed.notify_all()

    # --- the request, on the goal worker ---------------------------------------------------
    def request_plan(self, start: PoseStamped, goal: PoseStamped, tolerance: float,
                     service_wait_s: float, timeout_s: float, wait: Wait) -> PokePlan:
        """A plan from the explicit `start` to `goal`, or GoalEnded with the planner's reason."""
        asked = time.monotonic()
        deadline = asked + timeout_s
        wait(lambda: self._client.service_is_ready() or None, asked + service_wait_s,
             f'the planner is not available: no {PLAN_POKE_SERVICE} service within '
             f'{service_wait_s:g} s')
        request = GetPlan.Request(start=start, goal=goal, tolerance=tolerance)
        request_id = stamp_to_ns(start.header.stamp)
        while True:
            sent = time.monotonic()
            future = self._client.call_async(request)
            future.add_done_callback(self._notify)
            lost = False
            try:
                # Silence counts from the first send: a resend (a lost request, a busy retry)
                # must not restart it, or a planner killed mid-request would be resent to
                # every LOST_AFTER_S and never declared gone.
                lost = wait(lambda: future.done() or self._gone(asked) or self._lost(sent),
                            deadline, f'the planner did not answer within {timeout_s:g} s') \
                    and not future.done()
            finally:
                if not future.done():
                    self._client.remove_pending_request(future)
                    if not lost and self._cancel_client.service_is_ready():
                        # The goal ended while it was planned: abandon the request.
                        self._cancel_client.call_async(Trigger.Request())
            if lost:
                self._node.get_logger().warning(
                    f'{self._planner_node} is idle but never answered request {request_id}: '
                    'sending it again')
                continue
            path = future.result().plan
            if path.poses:
                return self._plan_of(path, wait)
            status = wait(lambda: self._failure_of(request_id, sent),
                          time.monotonic() + DELIVERY_WAIT_S, None)
            if status is None:
                raise GoalEnded(ExecutorState.FAILED, 'the planner answered without a plan '
                                'and published no status saying why')
            if not _flag(status, 'busy'):
                cause = FailureCause.OUT_OF_REACH if _flag(status, 'unmovable') else \
                    FailureCause.NO_PLAN
                raise GoalEnded(ExecutorState.FAILED,
                                f'the planner found no plan ({status.message}): '
                                f"{status.values.get('reason', '')}", cause)
            # Ask again once the planner is free (its health says idle: within milliseconds
            # of the answer to a request this client just abandoned, as on a preemption), or
            # after BUSY_RETRY_S if it is busy with somebody else's long request.
            wait(lambda: self._freed(sent), min(time.monotonic() + BUSY_RETRY_S, deadline),
                 None)

    def planner_scenario(self, timeout_s: float, wait: Wait) -> str:
        """The planner node's `scenario` parameter (a name or a path)."""
        future = self._parameter_call(lambda: self._parameters.get_parameters(['scenario']),
                                      timeout_s, wait)
        values = future.result().values
        if not values or values[0].type != Parameter.Type.STRING.value:
            raise GoalEnded(ExecutorState.FAILED, f'{self._planner_node} has no scenario '
                            'parameter to estimate the object with')
        return values[0].string_value

    def set_object_model(self, model: dict[str, float], timeout_s: float, wait: Wait) -> None:
        """Make the planner plan for this object (`object_friction`, `object_mass` and their
        `_std`: the planner node's parameters) from its next request."""
        parameters = [Parameter(name, value=float(value)) for name, value in model.items()]
        future = self._parameter_call(lambda: self._parameters.set_parameters(parameters),
                                      timeout_s, wait)
        refused = [r.reason for r in future.result().results if not r.successful]
        if refused:
            raise GoalEnded(ExecutorState.FAILED, f'{self._planner_node} refused the object '
                            f'model {model}: {"; ".join(refused)}')

    def _parameter_call(self, call: Callable[[], Future], timeout_s: float,
                        wait: Wait) -> Future:
        """A parameter service call to the planner node, answered within `timeout_s`."""
        deadline = time.monotonic() + timeout_s
        wait(lambda: self._parameters.services_are_ready() or None, deadline,
             f'the parameter services of {self._planner_node} are not available within '
             f'{timeout_s:g} s')
        while True:
            future = call()
            future.add_done_callback(self._notify)
            retry = min(time.monotonic() + PARAMETER_RETRY_S, deadline)
            wait(lambda: future.done() or None, retry,
                 None if retry < deadline else
                 f'{self._planner_node} did not answer a parameter request within '
                 f'{timeout_s:g} s')
            if future.done():
                return future

    def _gone(self, asked: float) -> None:
        """Raise GoalEnded(FAILED, PLANNER) if the planner has gone during a request first
        sent at `asked`: its service left the graph, or its health beat (once heard) stopped
        for `silence_s` (a killed process stays in the graph until discovery notices). Under
        the lock."""
        if not self._client.service_is_ready():
            raise GoalEnded(ExecutorState.FAILED, f'the planner ({self._planner_node}) is '
                            f'gone: {PLAN_POKE_SERVICE} disappeared during the request',
                            FailureCause.PLANNER)
        if self._heard is not None and \
                time.monotonic() - max(self._heard, asked) > self.silence_s:
            raise GoalEnded(ExecutorState.FAILED, f'the planner ({self._planner_node}) is '
                            f'gone: no health from it on {DIAGNOSTICS_TOPIC} for '
                            f'{self.silence_s:g} s during the request', FailureCause.PLANNER)

    def _lost(self, sent: float) -> bool | None:
        """True if the planner's health has said idle for LOST_AFTER_S since a request sent
        at `sent` that it has not answered: the request never reached it (under the lock)."""
        if self._idle_since is not None and \
                time.monotonic() - max(self._idle_since, sent) >= LOST_AFTER_S:
            return True
        return None

    def _freed(self, sent: float) -> bool | None:
        """True if the planner's health has said idle since a request sent at `sent` that it
        refused as busy, under the lock."""
        return True if self._idle_since is not None and self._idle_since >= sent else None

    def _failure_of(self, request_id: int, sent: float) -> Status | None:
        """The planner's failure status of request `request_id` sent at `sent` (a busy retry
        sends the same request again), under the lock."""
        return next((s for t, s in self._statuses
                     if t >= sent and s.message != PlanResult.SUCCESS.value
                     and s.values.get('request_id') == str(request_id)), None)

    def _plan_of(self, path: Path, wait: Wait) -> PokePlan:
        """The plan of a plan_poke answer: its poses and the poke sequence of its stamp."""
        stamp = stamp_to_ns(path.header.stamp)
        sequence = wait(lambda: self._sequences.get(stamp), time.monotonic() + DELIVERY_WAIT_S,
                        f'the planner published no poke sequence for its plan of stamp {stamp}')
        try:
            plan = PokePlan(poke_sequence_to_actions(sequence),
                            tuple(validate_pose_stamped(p) for p in path.poses))
        except (ContractError, ValueError) as exc:
            raise GoalEnded(ExecutorState.FAILED,
                            f'the planner sent an unusable plan: {exc}') from None
        if plan.num_pokes == 0:
            raise GoalEnded(ExecutorState.FAILED, 'the planner sent a plan without pokes')
        return plan


def _flag(status: Status, key: str) -> bool:
    """A planner status's boolean `key`, false if absent: `busy` (refused only because another
    request is being planned), `unmovable` (no poke of robot 1 can move the object from the
    start)."""
    try:
        return bool_value(status, key)
    except ContractError:
        return False
