"""executor_node: moves the object to each goal on /poke/goal by planning, poking and replanning.

A thin adapter around `poke_planner.execution.goal_run.GoalRun`, which makes the decisions:
this node runs the goal worker and talks through two clients, `PlannerClient` (planner_node)
and `DriverClient` (the arm driver). For every goal:

1. Every message on GOAL_TOPIC is a new goal and preempts the current one, a malformed one
   too: the current goal ends CANCELED 'preempted by a new goal'. A goal that fails
   `validation.validate_pose_stamped` (NaN/inf, frame other than 'world', unnormalised or
   tilted quaternion) ends FAILED with the check's reason.
2. The start: once no strike of an earlier goal is still running, the next object pose on
   OBJECT_POSE_TOPIC. Already in the goal region → SUCCEEDED.
3. PLANNING: plan_poke with that pose as an explicit start (frame 'world'), not frame '',
   stamped with the node's clock, 1 ns after the previous request if it has not moved
   (`IncreasingStamps`: the stamp is the request's id, echoed by the planner).
   The plan then starts exactly at the pose the executor compares against, also when
   replanning from a pose the driver reported, and the request does not depend on which
   pose the planner happened to receive last. The request's tolerance is the
   `goal_tolerance` parameter (> 0), so planner and executor test the same goal region.
   The pokes come from the latched poke sequence whose header.stamp is the answer's.
   A plan_poke answer without a plan ends FAILED with the reason the planner published on
   /poke_planner/status (the one whose `request_id` is the request's), unless it was a
   replan after a drift with pokes of the plan left: those are resumed
   (`GoalRun.plan_failed`); a refusal with
   `busy` true is retried until `planner_timeout_s`. A planner that goes away meanwhile
   (its service gone, or its health on /diagnostics silent for `planner_silence_s`) ends the
   goal FAILED at once, naming it; a goal that is preempted or canceled while it is planned
   abandons its request on /poke_planner/cancel, so the next goal's planning starts at once.
4. EXECUTING: poke k goes out on STRIKE_TOPIC (`strike_interface.strike_to_msg`, a new
   increasing stamp = strike id). A REFUSED strike (other than BUSY: the arm cannot make it
   from where the object rests) replans from the same pose; FAILED on STRIKE_STATUS_TOPIC
   (the object leaving the table is a FAILED strike) ends the goal FAILED with the driver's
   reason, as does a BUSY refusal. After
   DONE the observed pose is the resting pose the status reports, else the first object pose
   `rest_wait_s` after DONE; `GoalRun.poke_done` decides between the next poke, REPLANNING
   (from the observed pose), SUCCEEDED and FAILED. Before a plan's last poke it also
   replans when the object's offset from the plan, carried over to that poke's landing,
   leaves the landing less than `last_poke_margin_m` inside the goal region.
5. The arm driver (sim bridge) silent — no object pose and no strike status — for
   `driver_timeout_s` ends the goal FAILED, as does a strike not answered within
   `driver_timeout_s`, not finished within `strike_timeout_s`, and a goal not reached within
   `goal_timeout_s`. EXECUTOR_CANCEL_SERVICE ends it CANCELED. A strike in flight cannot be
   called back (the seam has no cancel): the next goal waits for it to end.

Status: /poke_executor/status (latched) carries `execution.ExecutionReport` — SPEC §5's keys,
then `task_time_s`, `goal_x`, `goal_y`, `goal_tolerance_m`, `goal_distance_m`, `failure` (a
`FailureCause` once FAILED) and the object estimate (`friction_estimate`, `mass_estimate` and
their `_std`) — once at start-up (IDLE), at every state change and after every poke.

The object model: with `estimate_object` (the default) every executed poke updates an
`ObjectEstimator` (a grid posterior over friction and mass that re-simulates the poke in a
world of the planner's `scenario`, read once from the planner node's parameters), and
before every plan request the planner's `object_friction`, `object_mass` and their `_std`
are set to the estimate through its parameter services. Each goal starts from the prior.

Time: stamps come from the node's clock (simulated time under `use_sim_time`), every
timeout and duration (planning, execution and task times too) from the steady clock, so a
simulated clock that runs fast (real_time_factor 0) or stops changes no timeout.

Threads: callbacks only record what arrived and wake the worker thread, which runs one goal
at a time; every wait of the worker is bounded and woken by callbacks, so cancel and new
goals are answered while it plans or executes. Callbacks share one ReentrantCallbackGroup
on a MultiThreadedExecutor (`spinning.SteadyMultiThreadedExecutor`), which also delivers the
planner's answer while the worker waits.
Parameters: config/executor.yaml, declared by `poke_interfaces_py.parameters` (a number
parameter also takes an integer). The thresholds and timeouts may be set at run time through
the standard parameter services and apply from the next goal (a goal keeps the values it
started with); `planner_node`, `estimate_object`, `model_step` and `estimation.*` are
read-only.
"""
from __future__ import annotations

import collections
import functools
import math
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from poke_interfaces_py.conversions import (
    executor_status, ns_to_stamp, planar_pose_to_pose_stamped, status_to_diagnostic,
)
from poke_interfaces_py.domain import ExecutorState, FailureCause, Level
from poke_interfaces_py.health import HealthPublisher
from poke_interfaces_py.names import (
    EXECUTOR_CANCEL_SERVICE, EXECUTOR_STATUS_TOPIC, GOAL_TOPIC, PLAN_POKE_SERVICE,
)
from poke_interfaces_py.parameters import (
    accept_run_time_changes, current_settings, declare_settings,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.reasons import GOAL_CANCELED, GOAL_PREEMPTED
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.settings import SettingError, setting, setting_specs
from poke_interfaces_py.spinning import SteadyMultiThreadedExecutor, run_node
from poke_interfaces_py.stamps import IncreasingStamps
from poke_interfaces_py.validation import ContractError, validate_pose_stamped
from poke_planner.execution.goal_run import GoalRun
from poke_planner.execution.object_estimate import EstimatorSettings, ObjectEstimator
from poke_planner.execution.policy import ExecutionPolicy
from poke_planner.execution.report import ExecutionReport
from poke_planner.nodes.driver_client import DriverClient, DriverTimeouts, PokeRefused
from poke_planner.nodes.goal_wait import GoalEnded, T, Wait
from poke_planner.nodes.planner_client import PlannerClient
from poke_sim_bridge.propagator import SimPropagator

NODE_NAME = 'executor_node'
SHUTDOWN_REASON = 'the executor is shutting down'
IDLE_REASON = f'waiting for a goal on {GOAL_TOPIC}'

NUM_THREADS = 4
"""Executor threads for the callbacks; the goal logic has its own worker thread."""

DELIVERY_GRACE_S = 1.0
"""A wait judges the arm driver silent only after this long (`_wait`), so that what queued up
while the goal's worker held the interpreter (building the estimator's simulator, say) is
read first: at a load average of 5-6, a stack test's executor blamed a live sim bridge for
3 s of silence at a goal's first wait."""

WAKE_PERIOD_S = 0.1
"""Longest a wait of the worker goes without checking its deadlines and the driver."""


HEALTH_KEYS = ('pokes_executed', 'replans', 'planning_time_s', 'execution_time_s',
               'position_error_m', 'goal_distance_m', 'failure', 'friction_estimate',
               'mass_estimate')
"""The status values the node's health on /diagnostics repeats (`failure` once FAILED)."""


@dataclass(frozen=True)
class ExecutorParameters:
    """The node's parameters: defaults, descriptions and ranges (config/executor.yaml)."""

    replan_position_m: float = setting(
        0.05, 'replan when the object ends a poke farther than this (m) from the planned pose',
        0.001, 1.0, read_only=False)
    replan_yaw_deg: float = setting(
        10.0, 'replan when the object ends a poke turned more than this (degrees) from the '
        'planned pose', 0.1, 180.0, read_only=False)
    last_poke_margin_m: float = setting(
        0.01, "before a plan's last poke: if the object's offset from the plan, carried over "
        'to where that poke lands, leaves the landing less than this far (m) inside the goal '
        'region, replan first (0: send it anyway)', 0.0, 1.0, read_only=False)
    max_replans: int = setting(
        10, 'replans allowed per goal; one more needed ends the goal FAILED', 0, 1000,
        read_only=False)
    goal_tolerance: float = setting(
        0.05, 'goal region radius (m): sent with every plan request and used to decide '
        'success', 0.001, 1.0, read_only=False)
    goal_timeout_s: float = setting(
        600.0, 'a goal not reached within this (s) ends FAILED', 1.0, 86400.0, read_only=False)
    planner_timeout_s: float = setting(
        300.0, 'longest wait (s) for one plan, busy-planner retries included', 1.0, 86400.0,
        read_only=False)
    planner_wait_s: float = setting(
        5.0, f'longest wait (s) for the {PLAN_POKE_SERVICE} service to be available',
        0.1, 3600.0, read_only=False)
    planner_silence_s: float = setting(
        6.0, 'the planner counts as gone after this long (s) without its health on '
        '/diagnostics (1 Hz, also while it plans) during a request, or at once when its '
        'service disappears', 0.1, 3600.0, read_only=False)
    driver_timeout_s: float = setting(
        5.0, 'the arm driver counts as gone after this long (s) without an object pose or a '
        'strike status, or without an answer to a strike', 0.1, 3600.0, read_only=False)
    strike_timeout_s: float = setting(
        30.0, 'longest one strike may take (s) from command to DONE', 0.1, 3600.0, read_only=False)
    rest_wait_s: float = setting(
        0.2, 'if a DONE status reports no resting pose: use the first object pose this long '
        '(s) after DONE', 0.0, 60.0, read_only=False)
    planner_node: str = setting(
        'planner_node', 'name of the planner node whose scenario and object model parameters '
        'the executor reads and sets')
    estimate_object: bool = setting(
        True, "learn the object's friction and mass from every executed poke and plan with "
        'the estimate (false: plan with the nominal object)')
    model_step: float = setting(
        0.05, 'the estimate is rounded to multiples of this fraction of nominal before the '
        "planner gets it (reuses the planner's per-object models)", 0.001, 1.0)

    @property
    def policy(self) -> ExecutionPolicy:
        return ExecutionPolicy(self.replan_position_m, math.radians(self.replan_yaw_deg),
                               self.max_replans, self.last_poke_margin_m)

    @property
    def driver_timeouts(self) -> DriverTimeouts:
        return DriverTimeouts(self.driver_timeout_s, self.strike_timeout_s, self.rest_wait_s)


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


class ExecutorNode(Node):
    """Executes goals with planner_node and the arm driver (see the module docstring)."""

    def __init__(self, *, context: Context | None = None,
                 parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, context=context, parameter_overrides=parameter_overrides)
        try:
            self.parameters: ExecutorParameters = declare_settings(self, ExecutorParameters)
        except SettingError:
            super().destroy_node()
            raise
        accept_run_time_changes(self, setting_specs(ExecutorParameters))
        try:
            self._estimation: EstimatorSettings = declare_settings(self, EstimatorSettings,
                                                                   'estimation.')
        except SettingError:
            super().destroy_node()
            raise
        self._estimators: dict[str, tuple[ObjectEstimator, SimPropagator]] = {}
        self._changed = threading.Condition()  # guards the fields below; notified on news
        self._queue: collections.deque[_Ticket] = collections.deque()
        self._current: _Ticket | None = None
        self._stopping = False
        self._request_stamps = IncreasingStamps()

        group = ReentrantCallbackGroup()
        self._status_pub = self.create_publisher(
            DiagnosticStatus, EXECUTOR_STATUS_TOPIC, qos_for(EXECUTOR_STATUS_TOPIC))
        self._driver = DriverClient(self, group, self._changed, self.parameters.driver_timeouts)
        self._planner = PlannerClient(self, group, self._changed, self.parameters.planner_node,
                                      self.parameters.planner_silence_s)
        self.create_subscription(PoseStamped, GOAL_TOPIC, self._on_goal,
                                 qos_for(GOAL_TOPIC), callback_group=group)
        self.create_service(Trigger, EXECUTOR_CANCEL_SERVICE, self._on_cancel,
                            callback_group=group)

        self._health = HealthPublisher(self, group)
        self._publish(ExecutionReport(reason=IDLE_REASON))
        self._worker = threading.Thread(target=self._work, name='goal_worker')
        self._worker.start()
        p = self.parameters
        self.get_logger().info(
            f'ready: replanning beyond {p.replan_position_m:g} m or {p.replan_yaw_deg:g}°, '
            f'goal tolerance {p.goal_tolerance:g} m, driver timeout {p.driver_timeout_s:g} s')

    def destroy_node(self) -> None:
        """Stop the worker (ending its goal without a status) before the node goes away."""
        with self._changed:
            self._stopping = True
            self._changed.notify_all()
        self._worker.join()
        for _, propagator in self._estimators.values():
            propagator.close()
        super().destroy_node()

    # --- callbacks: record, wake the worker ----------------------------------------------
    def _on_goal(self, msg: PoseStamped) -> None:
        with self._changed:
            for ticket in (self._current, *self._queue):
                if ticket is not None:
                    ticket.abort(GOAL_PREEMPTED)
            self._queue.append(_Ticket(msg))
            self._changed.notify_all()

    def _on_cancel(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        with self._changed:
            canceled = [t.abort(GOAL_CANCELED) for t in (self._current, *self._queue)
                        if t is not None]
            self._changed.notify_all()
        response.success = any(canceled)
        response.message = 'canceling the current goal' if response.success else \
            'there is no goal to cancel'
        return response

    # --- the worker: one goal at a time ---------------------------------------------------
    def _work(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._queue or self._stopping)
                if self._stopping:
                    return
                ticket = self._current = self._queue.popleft()
                self._apply_parameters()
                ticket.started = time.monotonic()
                ticket.deadline = ticket.started + self.parameters.goal_timeout_s
            self._run_goal(ticket)
            with self._changed:
                self._current = None

    def _apply_parameters(self) -> None:
        """The goal about to start runs with the parameters as they are now (thresholds and
        timeouts may have been set at run time)."""
        current: ExecutorParameters = current_settings(self, ExecutorParameters)
        if current != self.parameters:
            self.get_logger().info(f'parameters for the next goal: {current}')
        self.parameters = current
        self._driver.timeouts = current.driver_timeouts
        self._planner.silence_s = current.planner_silence_s

    def _run_goal(self, ticket: _Ticket) -> None:
        """Take one goal from its message to a terminal status."""
        p = self.parameters
        position = ticket.msg.pose.position
        run = GoalRun(GoalRegion((position.x, position.y), p.goal_tolerance), p.policy,
                      time.monotonic())
        wait = functools.partial(self._wait, ticket)
        try:
            try:
                validate_pose_stamped(ticket.msg)
            except ContractError as exc:
                raise GoalEnded(ExecutorState.FAILED, f'invalid goal: {exc}',
                                FailureCause.INVALID_GOAL) from None
            estimator = self._estimator(wait) if p.estimate_object else None
            if estimator is not None:
                run.estimate = estimator.reset()
            state = run.observe_start(self._driver.start_pose(wait), time.monotonic())
            self._report(run)
            while not state.is_terminal:
                if state is ExecutorState.EXECUTING:
                    label = f'poke {run.pokes_executed + 1}'
                    start, action = run.observed, run.next_action()
                    try:
                        resting = self._driver.poke(action, label, wait)
                    except PokeRefused as refusal:
                        state = run.poke_refused(str(refusal), time.monotonic(),
                                                 refusal.max_speed)
                    else:
                        if estimator is not None:
                            run.estimate = estimator.update(start, action, resting)
                        state = run.poke_done(resting, time.monotonic())
                else:
                    if estimator is not None:
                        self._planner.set_object_model(estimator.planning_model(p.model_step),
                                                       p.planner_wait_s, wait)
                    stamp = self._request_stamps.stamp(self.get_clock().now().nanoseconds)
                    request_start = planar_pose_to_pose_stamped(
                        run.observed, ns_to_stamp(stamp), self._driver.object_height)
                    try:
                        plan = self._planner.request_plan(
                            request_start, ticket.msg, p.goal_tolerance, p.planner_wait_s,
                            p.planner_timeout_s, wait)
                    except GoalEnded as end:
                        if end.state is not ExecutorState.FAILED:
                            raise
                        state = run.plan_failed(end.reason, end.cause, time.monotonic())
                    else:
                        state = run.plan_ready(plan, time.monotonic())
                self._report(run)
        except GoalEnded as end:
            if end.state is ExecutorState.FAILED:
                self._driver.forget_strike()
            run.finish(end.state, end.reason, time.monotonic(), end.cause)
            self._report(run)
        except Exception as exc:  # a bug must fail the goal, not kill the worker
            self.get_logger().error(f'goal failed on an internal error: {exc!r}')
            self._driver.forget_strike()
            run.finish(ExecutorState.FAILED, f'internal error: {exc!r}', time.monotonic())
            self._report(run)

    def _estimator(self, wait: Wait) -> ObjectEstimator:
        """The estimator of the planner's scenario, built on first use: a simulator of the
        nominal object that re-simulates executed pokes under candidate dynamics."""
        scenario_name = self._planner.planner_scenario(self.parameters.planner_wait_s, wait)
        if scenario_name not in self._estimators:
            try:
                scenario = load_scenario(scenario_name)
            except ScenarioError as exc:
                raise GoalEnded(ExecutorState.FAILED, f'cannot estimate the object: {exc}') \
                    from None
            propagator = SimPropagator(scenario)
            estimator = ObjectEstimator(scenario.object.friction, scenario.object.mass,
                                        propagator, self._estimation)
            self._estimators[scenario_name] = (estimator, propagator)
        return self._estimators[scenario_name][0]

    def _wait(self, ticket: _Ticket, ready: Callable[[], T | None], deadline: float,
              timeout_reason: str | None) -> T | None:
        """`ready()`'s first non-None value, checked whenever something arrives (`Wait`).

        Ends the goal (GoalEnded) when it is canceled or preempted, the node shuts down, the
        goal's time is up, or the arm driver has been silent for driver_timeout_s (counted
        from the goal's start at the earliest: the node may have started before the driver;
        and judged only once the wait has lasted DELIVERY_GRACE_S: work of the goal's own
        before it, such as building the estimator's simulator, can hold back the callbacks
        that note the driver's messages); at `deadline`, ends it FAILED with
        `timeout_reason`, or returns None if that is None.
        """
        silent_limit = self.parameters.driver_timeout_s
        judged_from = time.monotonic() + DELIVERY_GRACE_S
        with self._changed:
            while True:
                if self._stopping:
                    raise GoalEnded(ExecutorState.CANCELED, SHUTDOWN_REASON)
                if ticket.abort_reason is not None:
                    raise GoalEnded(ExecutorState.CANCELED, ticket.abort_reason)
                value = ready()
                if value is not None:
                    return value
                now = time.monotonic()
                if now >= ticket.deadline:
                    raise GoalEnded(ExecutorState.FAILED, 'the goal was not reached within '
                                    f'{self.parameters.goal_timeout_s:g} s', FailureCause.TIMEOUT)
                if now - max(self._driver.last_heard, ticket.started) > silent_limit \
                        and now >= judged_from:
                    raise GoalEnded(ExecutorState.FAILED,
                                    'the arm driver (sim bridge) is silent: no object pose and '
                                    f'no strike status for {silent_limit:g} s', FailureCause.DRIVER)
                if now >= deadline:
                    if timeout_reason is None:
                        return None
                    raise GoalEnded(ExecutorState.FAILED, timeout_reason, FailureCause.TIMEOUT)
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
        # The goal's state and the status's key numbers; a failed goal is a warning (REP 107:
        # the node works, but its last task did not).
        level = Level.WARN if report.state is ExecutorState.FAILED else Level.OK
        self._health.update(level, report.state.value.lower(), **{
            key: getattr(report, key) for key in HEALTH_KEYS if getattr(report, key) != ''})


def main(args: list[str] | None = None) -> int:
    """Run executor_node until Ctrl-C or SIGTERM; exit code 1 if a parameter is invalid."""
    return run_node(ExecutorNode, NODE_NAME, args,
                    lambda: SteadyMultiThreadedExecutor(num_threads=NUM_THREADS))
