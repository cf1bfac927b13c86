"""executor_node: moves the object to each goal on /poke/goal by planning, poking and replanning.

A thin adapter around `poke_planner.execution.GoalRun`, which makes the decisions; this node
does the talking. For every goal:

1. Every message on GOAL_TOPIC is a new goal and preempts the current one, a malformed one
   too: the current goal ends CANCELED 'preempted by a new goal'. A goal that fails
   `validation.validate_pose_stamped` (NaN/inf, frame other than 'world', unnormalised or
   tilted quaternion) ends FAILED with the check's reason.
2. The start: once no strike of an earlier goal is still running, the next object pose on
   OBJECT_POSE_TOPIC. Already in the goal region → SUCCEEDED.
3. PLANNING: plan_poke with that pose as an explicit start (frame 'world'), not frame ''.
   The plan then starts exactly at the pose the executor compares against, also when
   replanning from a pose the driver reported, and the request does not depend on which
   pose the planner happened to receive last. The request's tolerance is the
   `goal_tolerance` parameter (> 0), so planner and executor test the same goal region.
   The pokes come from the latched poke sequence whose header.stamp is the answer's.
   A plan_poke answer without a plan ends FAILED with the reason the planner published on
   /poke_planner/status; its 'busy' refusal is retried until `planner_timeout_s`.
4. EXECUTING: poke k goes out on STRIKE_TOPIC (`strike_interface.strike_to_msg`, a new
   increasing stamp = strike id). REFUSED or FAILED on STRIKE_STATUS_TOPIC (the object
   leaving the table is a FAILED strike) ends the goal FAILED with the driver's reason. After
   DONE the observed pose is the resting pose the status reports, else the first object pose
   `rest_wait_s` after DONE; `GoalRun.poke_done` decides between the next poke, REPLANNING
   (from the observed pose), SUCCEEDED and FAILED.
5. The arm driver (sim bridge) silent — no object pose and no strike status — for
   `driver_timeout_s` ends the goal FAILED, as does a strike not answered within
   `driver_timeout_s`, not finished within `strike_timeout_s`, and a goal not reached within
   `goal_timeout_s`. EXECUTOR_CANCEL_SERVICE ends it CANCELED. A strike in flight cannot be
   called back (the seam has no cancel): the next goal waits for it to end.

Status: /poke_executor/status (latched) carries `execution.ExecutionReport` — SPEC §5's keys,
then `task_time_s`, `goal_x`, `goal_y`, `goal_tolerance_m`, `goal_distance_m` — once at
start-up (IDLE), at every state change and after every poke.

Threads: callbacks only record what arrived and wake the worker thread, which runs one goal
at a time; every wait of the worker is bounded and woken by callbacks, so cancel and new
goals are answered while it plans or executes. Callbacks share one ReentrantCallbackGroup
on a MultiThreadedExecutor, which also delivers the planner's answer while the worker waits.
Parameters: config/executor.yaml; all read once at start-up (read-only).
"""
from __future__ import annotations

import collections
import math
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from typing import TypeVar

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from poke_interfaces_py.conversions import (
    diagnostic_to_status, executor_status, ns_to_stamp, planar_pose_to_pose_stamped,
    poke_sequence_to_actions, stamp_to_ns, status_to_diagnostic,
)
from poke_interfaces_py.domain import (
    ExecutorState, PlanarPose, PlanResult, PokePlan, Status, StrikeState,
)
from poke_interfaces_py.names import (
    EXECUTOR_CANCEL_SERVICE, EXECUTOR_STATUS_TOPIC, GOAL_TOPIC, OBJECT_POSE_TOPIC,
    PLAN_POKE_SERVICE, PLANNER_POKE_SEQUENCE_TOPIC, PLANNER_STATUS_TOPIC, STRIKE_STATUS_TOPIC,
    STRIKE_TOPIC,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.spinning import spin_until_shutdown
from poke_interfaces_py.strike_interface import (
    final_pose_of, strike_id_of, strike_state_of, strike_to_msg,
)
from poke_interfaces_py.validation import ContractError, validate_pose_stamped
from poke_planner.execution import ExecutionPolicy, ExecutionReport, GoalRun
from poke_planner.planner_node import BUSY_REASON

NODE_NAME = 'executor_node'
PREEMPTED_REASON = 'preempted by a new goal'
CANCELED_REASON = f'canceled on {EXECUTOR_CANCEL_SERVICE}'
SHUTDOWN_REASON = 'the executor is shutting down'
IDLE_REASON = f'waiting for a goal on {GOAL_TOPIC}'

NUM_THREADS = 4
"""Executor threads for the callbacks; the goal logic has its own worker thread."""

WAKE_PERIOD_S = 0.1
"""Longest a wait of the worker goes without checking its deadlines and the driver."""

DELIVERY_WAIT_S = 2.0
"""How long a message published just before the planner's answer (its poke sequence, its
status) may take to arrive after the answer."""

BUSY_RETRY_S = 0.5
"""Pause before asking a planner that was busy with another request again."""

SEQUENCE_MEMORY = 8
"""Poke sequences kept by stamp, to match the planner's answers with."""

T = TypeVar('T')


def _parameter(default: float | int, description: str, low: float | int,
               high: float | int) -> object:
    return field(default=default, metadata={'description': description, 'range': (low, high)})


@dataclass(frozen=True)
class ExecutorParameters:
    """The node's parameters: defaults, descriptions and ranges (config/executor.yaml)."""

    replan_position_m: float = _parameter(
        0.05, 'replan when the object ends a poke farther than this (m) from the planned pose',
        0.001, 1.0)
    replan_yaw_deg: float = _parameter(
        10.0, 'replan when the object ends a poke turned more than this (degrees) from the '
        'planned pose', 0.1, 180.0)
    max_replans: int = _parameter(
        10, 'replans allowed per goal; one more needed ends the goal FAILED', 0, 1000)
    goal_tolerance: float = _parameter(
        0.05, 'goal region radius (m): sent with every plan request and used to decide '
        'success', 0.001, 1.0)
    goal_timeout_s: float = _parameter(
        600.0, 'a goal not reached within this (s) ends FAILED', 1.0, 86400.0)
    planner_timeout_s: float = _parameter(
        300.0, 'longest wait (s) for one plan, busy-planner retries included', 1.0, 86400.0)
    planner_wait_s: float = _parameter(
        5.0, f'longest wait (s) for the {PLAN_POKE_SERVICE} service to be available',
        0.1, 3600.0)
    driver_timeout_s: float = _parameter(
        5.0, 'the arm driver counts as gone after this long (s) without an object pose or a '
        'strike status, or without an answer to a strike', 0.1, 3600.0)
    strike_timeout_s: float = _parameter(
        30.0, 'longest one strike may take (s) from command to DONE', 0.1, 3600.0)
    rest_wait_s: float = _parameter(
        0.2, 'if a DONE status reports no resting pose: use the first object pose this long '
        '(s) after DONE', 0.0, 60.0)

    @property
    def policy(self) -> ExecutionPolicy:
        return ExecutionPolicy(self.replan_position_m, math.radians(self.replan_yaw_deg),
                               self.max_replans)


class _PokeRefused(Exception):
    """The arm driver cannot carry out a poke from where the object rests (not 'busy')."""


class _GoalEnded(Exception):
    """Ends the goal in progress as FAILED or CANCELED, with a reason."""

    def __init__(self, state: ExecutorState, reason: str) -> None:
        super().__init__(reason)
        self.state = state
        self.reason = reason


@dataclass
class _Ticket:
    """A goal message and, once it must stop, why (set under the node's lock)."""

    msg: PoseStamped
    abort_reason: str | None = None
    started: float = 0.0
    deadline: float = float('inf')

    def abort(self, reason: str) -> bool:
        """Ask the goal to stop with `reason`, unless it was asked already."""
        if self.abort_reason is not None:
            return False
        self.abort_reason = reason
        return True


@dataclass
class _Strike:
    """The latest strike sent: its id, when, and what the driver answered so far."""

    strike_id: int
    sent: float
    answered: bool = False
    terminal: Status | None = None
    ended: float = 0.0


class ExecutorNode(Node):
    """Executes goals with planner_node and the arm driver (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self.parameters = self._read_parameters()
        self._policy = self.parameters.policy
        self._changed = threading.Condition()  # guards the fields below; notified on news
        self._queue: collections.deque[_Ticket] = collections.deque()
        self._current: _Ticket | None = None
        self._stopping = False
        self._pose: PoseStamped | None = None
        self._pose_time = -float('inf')
        self._driver_heard = -float('inf')
        self._strike: _Strike | None = None
        self._last_strike_id = 0
        self._sequences: collections.OrderedDict[int, MultiDOFJointTrajectory] = \
            collections.OrderedDict()
        self._planner_statuses: collections.deque[tuple[float, Status]] = \
            collections.deque(maxlen=32)

        group = ReentrantCallbackGroup()
        self._status_pub = self.create_publisher(
            DiagnosticStatus, EXECUTOR_STATUS_TOPIC, qos_for(EXECUTOR_STATUS_TOPIC))
        self._strike_pub = self.create_publisher(
            MultiDOFJointTrajectory, STRIKE_TOPIC, qos_for(STRIKE_TOPIC))
        self.create_subscription(PoseStamped, GOAL_TOPIC, self._on_goal,
                                 qos_for(GOAL_TOPIC), callback_group=group)
        self.create_subscription(PoseStamped, OBJECT_POSE_TOPIC, self._on_object_pose,
                                 qos_for(OBJECT_POSE_TOPIC), callback_group=group)
        self._strike_status_sub = self.create_subscription(
            DiagnosticStatus, STRIKE_STATUS_TOPIC, self._on_strike_status,
            qos_for(STRIKE_STATUS_TOPIC), callback_group=group)
        self.create_subscription(MultiDOFJointTrajectory, PLANNER_POKE_SEQUENCE_TOPIC,
                                 self._on_poke_sequence, qos_for(PLANNER_POKE_SEQUENCE_TOPIC),
                                 callback_group=group)
        self.create_subscription(DiagnosticStatus, PLANNER_STATUS_TOPIC,
                                 self._on_planner_status, qos_for(PLANNER_STATUS_TOPIC),
                                 callback_group=group)
        self._plan_client = self.create_client(GetPlan, PLAN_POKE_SERVICE,
                                               callback_group=group)
        self.create_service(Trigger, EXECUTOR_CANCEL_SERVICE, self._on_cancel,
                            callback_group=group)

        self._publish(ExecutionReport(reason=IDLE_REASON))
        self._worker = threading.Thread(target=self._work, name='goal_worker')
        self._worker.start()
        p = self.parameters
        self.get_logger().info(
            f'ready: replanning beyond {p.replan_position_m:g} m or {p.replan_yaw_deg:g}°, '
            f'goal tolerance {p.goal_tolerance:g} m, driver timeout {p.driver_timeout_s:g} s')

    def _read_parameters(self) -> ExecutorParameters:
        """Declare every parameter (read-only, with its range) and read it once."""
        values = {}
        for f in fields(ExecutorParameters):
            low, high = f.metadata['range']
            descriptor = ParameterDescriptor(description=f.metadata['description'],
                                             read_only=True)
            if isinstance(f.default, float):
                descriptor.floating_point_range = [
                    FloatingPointRange(from_value=float(low), to_value=float(high))]
            else:
                descriptor.integer_range = [IntegerRange(from_value=low, to_value=high)]
            values[f.name] = self.declare_parameter(f.name, f.default, descriptor).value
        return ExecutorParameters(**values)

    def destroy_node(self) -> None:
        """Stop the worker (ending its goal without a status) before the node goes away."""
        with self._changed:
            self._stopping = True
            self._changed.notify_all()
        self._worker.join()
        super().destroy_node()

    # --- callbacks: record, wake the worker ----------------------------------------------
    def _on_goal(self, msg: PoseStamped) -> None:
        with self._changed:
            for ticket in (self._current, *self._queue):
                if ticket is not None:
                    ticket.abort(PREEMPTED_REASON)
            self._queue.append(_Ticket(msg))
            self._changed.notify_all()

    def _on_cancel(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        with self._changed:
            canceled = [t.abort(CANCELED_REASON) for t in (self._current, *self._queue)
                        if t is not None]
            self._changed.notify_all()
        response.success = any(canceled)
        response.message = 'canceling the current goal' if response.success else \
            'there is no goal to cancel'
        return response

    def _on_object_pose(self, msg: PoseStamped) -> None:
        try:
            validate_pose_stamped(msg)
        except ContractError as exc:
            self.get_logger().warning(f'ignoring an object pose: {exc}',
                                      throttle_duration_sec=5.0)
            return
        with self._changed:
            self._pose, self._pose_time = msg, time.monotonic()
            self._driver_heard = self._pose_time
            self._changed.notify_all()

    def _on_strike_status(self, msg: DiagnosticStatus) -> None:
        try:
            status = diagnostic_to_status(msg)
            strike_id, state = strike_id_of(status), strike_state_of(status)
        except ContractError as exc:
            self.get_logger().warning(f'ignoring a strike status: {exc}')
            return
        with self._changed:
            self._driver_heard = time.monotonic()
            strike = self._strike
            if strike is not None and strike.strike_id == strike_id and strike.terminal is None:
                strike.answered = True
                if state.is_terminal:
                    strike.terminal, strike.ended = status, self._driver_heard
            self._changed.notify_all()

    def _on_poke_sequence(self, msg: MultiDOFJointTrajectory) -> None:
        with self._changed:
            self._sequences[stamp_to_ns(msg.header.stamp)] = msg
            while len(self._sequences) > SEQUENCE_MEMORY:
                self._sequences.popitem(last=False)
            self._changed.notify_all()

    def _on_planner_status(self, msg: DiagnosticStatus) -> None:
        try:
            status = diagnostic_to_status(msg)
        except ContractError as exc:
            self.get_logger().warning(f'ignoring a planner status: {exc}')
            return
        with self._changed:
            self._planner_statuses.append((time.monotonic(), status))
            self._changed.notify_all()

    def _notify(self, *_: object) -> None:
        with self._changed:
            self._changed.notify_all()

    # --- the worker: one goal at a time ---------------------------------------------------
    def _work(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._queue or self._stopping)
                if self._stopping:
                    return
                ticket = self._current = self._queue.popleft()
                ticket.started = time.monotonic()
                ticket.deadline = ticket.started + self.parameters.goal_timeout_s
            self._run_goal(ticket)
            with self._changed:
                self._current = None

    def _run_goal(self, ticket: _Ticket) -> None:
        """Take one goal from its message to a terminal status."""
        position = ticket.msg.pose.position
        run = GoalRun(GoalRegion((position.x, position.y), self.parameters.goal_tolerance),
                      self._policy, time.monotonic())
        try:
            try:
                validate_pose_stamped(ticket.msg)
            except ContractError as exc:
                raise _GoalEnded(ExecutorState.FAILED, f'invalid goal: {exc}') from None
            state = run.observe_start(self._start_pose(ticket), time.monotonic())
            self._report(run)
            while not state.is_terminal:
                if state is ExecutorState.EXECUTING:
                    try:
                        state = run.poke_done(self._poke(ticket, run), time.monotonic())
                    except _PokeRefused as refusal:
                        state = run.poke_refused(str(refusal), time.monotonic())
                else:
                    state = run.plan_ready(self._request_plan(ticket, run.observed),
                                           time.monotonic())
                self._report(run)
        except _GoalEnded as end:
            if end.state is ExecutorState.FAILED:
                self._forget_strike()
            run.finish(end.state, end.reason, time.monotonic())
            self._report(run)
        except Exception as exc:  # a bug must fail the goal, not kill the worker
            self.get_logger().error(f'goal failed on an internal error: {exc!r}')
            self._forget_strike()
            run.finish(ExecutorState.FAILED, f'internal error: {exc!r}', time.monotonic())
            self._report(run)

    def _forget_strike(self) -> None:
        """A failed goal's strike is not waited for: it ended, or its driver is gone."""
        with self._changed:
            self._strike = None

    def _start_pose(self, ticket: _Ticket) -> PlanarPose:
        """The object pose to plan from, once an earlier goal's strike has ended."""
        strike = self._strike
        if strike is not None and strike.terminal is None:
            self._await_strike_end(ticket, strike)
        # Stamped after now: a pose published before (say) a reset of the world, but
        # delivered late, must not be planned from.
        return self._pose_after(ticket, time.monotonic(),
                                published_after_ns=self.get_clock().now().nanoseconds)

    def _request_plan(self, ticket: _Ticket, start: PlanarPose) -> PokePlan:
        """A plan from `start` to the goal, or _GoalEnded with the planner's reason."""
        p = self.parameters
        asked = time.monotonic()
        deadline = asked + p.planner_timeout_s
        self._wait(ticket, lambda: self._plan_client.service_is_ready() or None,
                   asked + p.planner_wait_s,
                   f'the planner is not available: no {PLAN_POKE_SERVICE} service within '
                   f'{p.planner_wait_s:g} s')
        request = GetPlan.Request(
            start=planar_pose_to_pose_stamped(start, self.get_clock().now().to_msg(),
                                              self._pose.pose.position.z),
            goal=ticket.msg, tolerance=p.goal_tolerance)
        while True:
            sent = time.monotonic()
            future = self._plan_client.call_async(request)
            future.add_done_callback(self._notify)
            try:
                self._wait(ticket, lambda: future.done() or None, deadline,
                           f'the planner did not answer within {p.planner_timeout_s:g} s')
            finally:
                if not future.done():
                    self._plan_client.remove_pending_request(future)
            path = future.result().plan
            if path.poses:
                return self._plan_of(ticket, path)
            status = self._wait(ticket, lambda: self._planner_failure_since(sent),
                                time.monotonic() + DELIVERY_WAIT_S, None)
            if status is None:
                raise _GoalEnded(ExecutorState.FAILED, 'the planner answered without a plan '
                                 'and published no status saying why')
            reason = status.values.get('reason', '')
            if reason != BUSY_REASON:
                raise _GoalEnded(ExecutorState.FAILED,
                                 f'the planner found no plan ({status.message}): {reason}')
            self._wait(ticket, lambda: None, min(time.monotonic() + BUSY_RETRY_S, deadline),
                       None)

    def _planner_failure_since(self, sent: float) -> Status | None:
        """The first failure status of the planner received after `sent` (under the lock)."""
        return next((s for t, s in self._planner_statuses
                     if t >= sent and s.message != PlanResult.SUCCESS.value), None)

    def _plan_of(self, ticket: _Ticket, path: Path) -> PokePlan:
        """The plan of a plan_poke answer: its poses and the poke sequence of its stamp."""
        stamp = stamp_to_ns(path.header.stamp)
        sequence = self._wait(ticket, lambda: self._sequences.get(stamp),
                              time.monotonic() + DELIVERY_WAIT_S,
                              f'the planner published no poke sequence for its plan of '
                              f'stamp {stamp}')
        try:
            plan = PokePlan(poke_sequence_to_actions(sequence),
                            tuple(validate_pose_stamped(p) for p in path.poses))
        except (ContractError, ValueError) as exc:
            raise _GoalEnded(ExecutorState.FAILED,
                             f'the planner sent an unusable plan: {exc}') from None
        if plan.num_pokes == 0:
            raise _GoalEnded(ExecutorState.FAILED, 'the planner sent a plan without pokes')
        return plan

    def _poke(self, ticket: _Ticket, run: GoalRun) -> PlanarPose:
        """Send the run's next poke; the object's resting pose after DONE."""
        p = self.parameters
        label = f'poke {run.pokes_executed + 1}'
        self._wait(ticket, lambda: (self._strike_pub.get_subscription_count() > 0
                                    and self._strike_status_sub.get_publisher_count() > 0)
                   or None, time.monotonic() + p.driver_timeout_s,
                   f'the arm driver is not connected: nothing subscribes to {STRIKE_TOPIC} '
                   f'or publishes on {STRIKE_STATUS_TOPIC}')
        self._last_strike_id = max(self.get_clock().now().nanoseconds, self._last_strike_id + 1)
        strike = _Strike(self._last_strike_id, time.monotonic())
        with self._changed:
            self._strike = strike
        self._strike_pub.publish(strike_to_msg(run.next_action(), ns_to_stamp(strike.strike_id)))
        self._wait(ticket, lambda: strike.answered or None, strike.sent + p.driver_timeout_s,
                   f'the arm driver is not answering: {label} (strike {strike.strike_id}) '
                   f'was neither accepted nor refused within {p.driver_timeout_s:g} s')
        status = self._await_strike_end(ticket, strike)
        reason = status.values.get('reason', '')
        state = strike_state_of(status)
        if state is StrikeState.REFUSED and not reason.startswith('busy'):
            raise _PokeRefused(reason)
        if state is not StrikeState.DONE:
            verb = 'refused' if state is StrikeState.REFUSED else 'failed'
            raise _GoalEnded(ExecutorState.FAILED, f'the arm driver {verb} {label}: {reason}')
        try:
            resting = final_pose_of(status)
        except ContractError as exc:
            raise _GoalEnded(ExecutorState.FAILED,
                             f'the arm driver reported an unusable pose after {label}: {exc}'
                             ) from None
        return resting if resting is not None else \
            self._pose_after(ticket, strike.ended + p.rest_wait_s)

    def _await_strike_end(self, ticket: _Ticket, strike: _Strike) -> Status:
        """The terminal status of `strike`, within strike_timeout_s of sending it."""
        limit = self.parameters.strike_timeout_s
        return self._wait(ticket, lambda: strike.terminal, strike.sent + limit,
                          f'the arm driver did not finish strike {strike.strike_id} within '
                          f'{limit:g} s')

    def _pose_after(self, ticket: _Ticket, after: float,
                    published_after_ns: int = 0) -> PlanarPose:
        """The first object pose received at or after monotonic time `after` (and stamped
        at or after `published_after_ns`)."""
        limit = self.parameters.driver_timeout_s

        def fresh() -> PoseStamped | None:
            if self._pose is None or self._pose_time < after:
                return None
            return self._pose if stamp_to_ns(self._pose.header.stamp) >= published_after_ns \
                else None

        msg = self._wait(ticket, fresh,
                         max(after, time.monotonic()) + limit,
                         f'no object pose on {OBJECT_POSE_TOPIC} for {limit:g} s: the arm '
                         'driver (sim bridge) is not publishing')
        return validate_pose_stamped(msg)

    def _wait(self, ticket: _Ticket, ready: Callable[[], T | None], deadline: float,
              timeout_reason: str | None) -> T | None:
        """`ready()`'s first non-None value, checked whenever something arrives.

        Ends the goal (_GoalEnded) when it is canceled or preempted, the node shuts down, the
        goal's time is up, or the arm driver has been silent for driver_timeout_s (counted
        from the goal's start at the earliest: the node may have started before the driver); at
        `deadline`, ends it FAILED with `timeout_reason`, or returns None if that is None.
        """
        silent_limit = self.parameters.driver_timeout_s
        with self._changed:
            while True:
                if self._stopping:
                    raise _GoalEnded(ExecutorState.CANCELED, SHUTDOWN_REASON)
                if ticket.abort_reason is not None:
                    raise _GoalEnded(ExecutorState.CANCELED, ticket.abort_reason)
                value = ready()
                if value is not None:
                    return value
                now = time.monotonic()
                if now >= ticket.deadline:
                    raise _GoalEnded(ExecutorState.FAILED, 'the goal was not reached within '
                                     f'{self.parameters.goal_timeout_s:g} s')
                if now - max(self._driver_heard, ticket.started) > silent_limit:
                    raise _GoalEnded(ExecutorState.FAILED,
                                     'the arm driver (sim bridge) is silent: no object pose and '
                                     f'no strike status for {silent_limit:g} s')
                if now >= deadline:
                    if timeout_reason is None:
                        return None
                    raise _GoalEnded(ExecutorState.FAILED, timeout_reason)
                self._changed.wait(min(WAKE_PERIOD_S, deadline - now, ticket.deadline - now))

    # --- status ---------------------------------------------------------------------------
    def _report(self, run: GoalRun) -> None:
        """Publish and log the run's status, unless the node is shutting down."""
        if self._stopping:
            return
        report = run.report(time.monotonic())
        self.get_logger().info(f'{report.state.value}: {report.reason}')
        self._publish(report)

    def _publish(self, report: ExecutionReport) -> None:
        self._status_pub.publish(status_to_diagnostic(executor_status(**asdict(report))))


def main(args: list[str] | None = None) -> int:
    """Run executor_node until Ctrl-C or SIGTERM; exit code 1 if a parameter is invalid."""
    rclpy.init(args=args)
    node = None
    try:
        node = ExecutorNode()
        spin_until_shutdown(node, MultiThreadedExecutor(num_threads=NUM_THREADS))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterException as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f'cannot start: {exc}')
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
