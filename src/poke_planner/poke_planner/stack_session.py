"""One running stack and one goal at a time: the shared core of `demo_runner` and `stack_benchmark`.

`running_stack` starts the installed nodes of a scenario as separate processes (through
`stack_launcher.Stack`, in their own DDS domain): optionally recorder_node first, so the bag
holds the whole run, then sim_bridge_node, planner_node and executor_node with their
parameter files from config/. It yields a `StackClient` once the stack is up and, on the way
out, stops the recorder first (SIGINT, so the bag is closed) and then the other nodes.

`StackClient.run_goal` publishes a scenario's goal on /poke/goal, reports progress as the
executor's status changes (plus a heartbeat), and returns the outcome once the executor
reaches a terminal state, or cancels the goal when the time is up.
"""
from __future__ import annotations

import math
import os
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.srv import GetPlan
from rclpy.client import Client
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger

from poke_interfaces_py.conversions import (
    diagnostic_to_status, float_value, int_value, planar_pose_to_pose_stamped,
)
from poke_interfaces_py.domain import ExecutorState, PlanarPose, Status
from poke_interfaces_py.names import (
    EXECUTOR_CANCEL_SERVICE, EXECUTOR_STATUS_TOPIC, GOAL_TOPIC, OBJECT_POSE_TOPIC,
    PLAN_POKE_SERVICE, SIM_RESET_SERVICE,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.validation import ContractError
from poke_planner.executor_node import PREEMPTED_REASON
from poke_planner.stack_launcher import NodeSpec, Stack, find_install_dir

Report = Callable[[str], None]

RECORDER = 'recorder_node'
READY_TIMEOUT_S = 60.0
"""Bound on the stack coming up: processes start twice (venv hook) and load PyBullet."""
SERVICE_TIMEOUT_S = 30.0
"""Bound on one reset or cancel call; a reset rebuilds the PyBullet world."""
GOAL_RETRY_S = 3.0
"""A goal the executor has not answered within this long is sent again: a volatile sample
published right after discovery can miss a reader that has not matched it on its side yet."""
HEARTBEAT_S = 5.0
POSE_SETTLE_S = 0.5
"""After a reset, time for every node to receive poses of the new run before the next goal."""
RECORDER_SETTLE_S = 1.0
"""Time the recorder gets, before it is stopped, for messages still on their way to it (the
terminal status the client has just seen, say): once stopped it drops what it has not taken."""
LOG_TAIL_LINES = 20
TIMED_OUT = 'TIMEOUT'
"""`GoalOutcome.state` when no terminal executor state arrived in time."""


class StackError(RuntimeError):
    """The stack did not come up, a node died or a service did not answer; the text says which."""


def params_file(package: str, name: str) -> Path:
    """config/<name>.yaml: the installed share/<package>/config copy, else the workspace's.

    The workspace is the parent of the install/ directory in use, else the current directory.
    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(package)) / 'config')
    except (ImportError, LookupError, ValueError):
        pass
    candidates += [find_install_dir().parent / 'config', Path.cwd() / 'config']
    for directory in candidates:
        if (directory / f'{name}.yaml').is_file():
            return directory / f'{name}.yaml'
    raise StackError(f"no {name}.yaml in {', '.join(map(str, candidates))}: build and source "
                     'the workspace, or run from its top directory')


def stack_nodes(scenario: Scenario, real_time_factor: float,
                disturbance_seed: int | None = None,
                bag_dir: Path | None = None) -> list[NodeSpec]:
    """The nodes of one stack in start order: the recorder (if `bag_dir`) first.

    Sim bridge and planner load the scenario's own file; the executor tests success against
    the scenario's goal tolerance. `disturbance_seed` not None enables the sim bridge's
    disturbance with that seed.
    """
    sim_parameters: dict[str, object] = {'scenario': scenario.source,
                                         'real_time_factor': float(real_time_factor)}
    if disturbance_seed is not None:
        sim_parameters.update({'disturbance.enabled': True, 'disturbance.seed': disturbance_seed})
    nodes = [
        NodeSpec('poke_sim_bridge', 'sim_bridge_node',
                 [str(params_file('poke_sim_bridge', 'sim_bridge'))], sim_parameters),
        NodeSpec('poke_planner', 'planner_node', [str(params_file('poke_planner', 'planner'))],
                 {'scenario': scenario.source}),
        NodeSpec('poke_planner', 'executor_node', [str(params_file('poke_planner', 'executor'))],
                 {'goal_tolerance': float(scenario.goal.tolerance)}),
    ]
    if bag_dir is not None:
        nodes.insert(0, NodeSpec('poke_planner', RECORDER, parameters={'output': str(bag_dir)}))
    return nodes


@dataclass(frozen=True)
class GoalOutcome:
    """How one goal ended, from the executor's last status (times in s, distances in m).

    `position_error_m` is SPEC §5's: the last observed pose against the plan's prediction;
    `goal_distance_m` is how far that pose is from the goal (NaN if the executor omits it).
    """

    state: str
    reason: str
    pokes_executed: int = 0
    replans: int = 0
    planning_time_s: float = math.nan
    execution_time_s: float = math.nan
    task_time_s: float = math.nan
    position_error_m: float = math.nan
    goal_distance_m: float = math.nan
    wall_time_s: float = math.nan

    @classmethod
    def from_status(cls, status: Status, wall_time_s: float) -> GoalOutcome:
        """The outcome a status reports; task time is planning + execution if not given."""
        planning = float_value(status, 'planning_time_s')
        execution = float_value(status, 'execution_time_s')
        return cls(state=status.message, reason=status.values.get('reason', ''),
                   pokes_executed=int_value(status, 'pokes_executed'),
                   replans=int_value(status, 'replans'), planning_time_s=planning,
                   execution_time_s=execution,
                   task_time_s=_optional_float(status, 'task_time_s', planning + execution),
                   position_error_m=float_value(status, 'position_error_m'),
                   goal_distance_m=_optional_float(status, 'goal_distance_m', math.nan),
                   wall_time_s=wall_time_s)

    @property
    def succeeded(self) -> bool:
        return self.state == ExecutorState.SUCCEEDED.value

    def text(self) -> str:
        """One line: state, pokes, replans, times and the final errors."""
        reason = f' ({self.reason})' if self.reason else ''
        return (f'{self.state}{reason}: {self.pokes_executed} pokes, {self.replans} replans; '
                f'planning {self.planning_time_s:.2f} s, execution {self.execution_time_s:.2f} s, '
                f'task {self.task_time_s:.2f} s; final position error '
                f'{_metres(self.position_error_m)} from the plan, '
                f'{_metres(self.goal_distance_m)} from the goal')


def _optional_float(status: Status, key: str, default: float) -> float:
    """values[key] as a float if the status has it (beyond SPEC §5's keys), else `default`."""
    return float_value(status, key) if key in status.values else default


def executor_state(status: Status) -> ExecutorState:
    """The state word of an executor status; ContractError for a word outside the vocabulary."""
    try:
        return ExecutorState(status.message)
    except ValueError:
        raise ContractError(f'{EXECUTOR_STATUS_TOPIC} message {status.message!r} is not one of '
                            f'{", ".join(s.value for s in ExecutorState)}') from None


def _answers_goal(status: Status) -> bool:
    """Whether a status that arrived after a goal was sent is about that goal: not IDLE, and
    not the end of an earlier goal that the new one preempted."""
    state = executor_state(status)
    return state is not ExecutorState.IDLE and not (
        state is ExecutorState.CANCELED and status.values.get('reason') == PREEMPTED_REASON)


def _metres(value: float) -> str:
    return 'n/a' if math.isnan(value) else f'{value:.3f} m'


def _progress_line(elapsed: float, status: Status) -> str:
    line = (f'{elapsed:7.1f} s  {status.message:<10} '
            f'pokes {int_value(status, "pokes_executed")}, '
            f'replans {int_value(status, "replans")}, '
            f'position error {_metres(float_value(status, "position_error_m"))}, '
            f'goal distance {_metres(_optional_float(status, "goal_distance_m", math.nan))}')
    reason = status.values.get('reason')
    return f'{line} — {reason}' if reason else line


class StackClient:
    """A node of this process in the stack's domain: sends goals, resets, watches the executor.

    It lives in a private rclpy Context without rclpy's signal handlers, so Ctrl-C and
    SIGTERM stay with the calling program (see `interrupt_on_sigterm`).
    """

    def __init__(self, stack: Stack) -> None:
        self._stack = stack
        # The rmw reads the discovery range from the environment when the context starts.
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = stack.env['ROS_AUTOMATIC_DISCOVERY_RANGE']
        self._context = Context()
        rclpy.init(context=self._context, domain_id=stack.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node('stack_client', context=self._context)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self.statuses: list[Status] = []
        self.pose_count = 0
        self._goal_pub = self._node.create_publisher(PoseStamped, GOAL_TOPIC,
                                                     qos_for(GOAL_TOPIC))
        self._status_sub = self._node.create_subscription(
            DiagnosticStatus, EXECUTOR_STATUS_TOPIC,
            lambda msg: self.statuses.append(diagnostic_to_status(msg)),
            qos_for(EXECUTOR_STATUS_TOPIC))
        self._node.create_subscription(PoseStamped, OBJECT_POSE_TOPIC, self._on_pose,
                                       qos_for(OBJECT_POSE_TOPIC))
        self._plan_client = self._node.create_client(GetPlan, PLAN_POKE_SERVICE)
        self._reset_client = self._node.create_client(Trigger, SIM_RESET_SERVICE)
        self._cancel_client = self._node.create_client(Trigger, EXECUTOR_CANCEL_SERVICE)

    def _on_pose(self, msg: PoseStamped) -> None:
        self.pose_count += 1

    # --- waiting ---------------------------------------------------------------------------
    def _spin_once(self) -> None:
        """Handle pending messages; StackError if a node of the stack has exited."""
        for name, process in self._stack.processes.items():
            if process.poll() is not None:
                tail = self._stack.log_text(name).splitlines()[-LOG_TAIL_LINES:]
                raise StackError(f'{name} exited with code {process.returncode}; the end of '
                                 f'its log:\n' + '\n'.join(tail))
        self._executor.spin_once(timeout_sec=0.05)

    def _spin_until(self, condition: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                return False
            self._spin_once()
        return True

    def wait_ready(self, goal_subscribers: int, timeout: float = READY_TIMEOUT_S) -> None:
        """Until poses flow, the executor and recorder listen, and the services answer."""
        checks: dict[str, Callable[[], bool]] = {
            f'poses on {OBJECT_POSE_TOPIC}': lambda: self.pose_count > 0,
            f'a publisher of {EXECUTOR_STATUS_TOPIC}':
                lambda: self._status_sub.get_publisher_count() > 0,
            f'{goal_subscribers} subscriber(s) of {GOAL_TOPIC}':
                lambda: self._goal_pub.get_subscription_count() >= goal_subscribers,
            f'the {PLAN_POKE_SERVICE} service': self._plan_client.service_is_ready,
            f'the {SIM_RESET_SERVICE} service': self._reset_client.service_is_ready,
        }
        if not self._spin_until(lambda: all(check() for check in checks.values()), timeout):
            missing = [what for what, check in checks.items() if not check()]
            raise StackError(f'the stack did not come up within {timeout:.0f} s: no '
                             + ', no '.join(missing) + f' (logs: {self._stack.log_dir})')

    def _call(self, client: Client, service: str) -> Trigger.Response:
        future = client.call_async(Trigger.Request())
        if not self._spin_until(future.done, SERVICE_TIMEOUT_S):
            client.remove_pending_request(future)
            raise StackError(f'{service} did not answer within {SERVICE_TIMEOUT_S:.0f} s')
        return future.result()

    # --- commands --------------------------------------------------------------------------
    def reset_sim(self) -> str:
        """Put the sim back at the scenario's start (a new disturbance draw); its message."""
        response = self._call(self._reset_client, SIM_RESET_SERVICE)
        if not response.success:
            raise StackError(f'{SIM_RESET_SERVICE} refused: {response.message}')
        settled = time.monotonic() + POSE_SETTLE_S
        self._spin_until(lambda: time.monotonic() >= settled, POSE_SETTLE_S + 1.0)
        return response.message

    def run_goal(self, scenario: Scenario, timeout: float, report: Report) -> GoalOutcome:
        """Send the scenario's goal and wait for a terminal state; cancel after `timeout` s.

        Progress goes to `report`: a line per executor status change, a heartbeat every
        HEARTBEAT_S without one. Only statuses received after the goal was sent count, from
        the first that answers it (`_answers_goal`) on.
        """
        goal = PlanarPose(*scenario.goal.position, 0.0)
        msg = planar_pose_to_pose_stamped(goal, self._node.get_clock().now().to_msg(),
                                          scenario.object.half_height)
        start = time.monotonic()
        deadline = start + timeout
        seen = len(self.statuses)
        self._goal_pub.publish(msg)
        report(f'goal ({goal.x:.3f}, {goal.y:.3f}) sent on {GOAL_TOPIC}')
        sent = last_line = start
        latest: Status | None = None
        acknowledged = False
        while time.monotonic() < deadline:
            self._spin_once()
            now = time.monotonic()
            for status in self.statuses[seen:]:
                state = executor_state(status)
                acknowledged = acknowledged or _answers_goal(status)
                if latest is None or (status.message, status.values) != (latest.message,
                                                                        latest.values):
                    report(_progress_line(now - start, status))
                    last_line = now
                latest = status
                if acknowledged and state.is_terminal:
                    return GoalOutcome.from_status(status, now - start)
            seen = len(self.statuses)
            if not acknowledged and now - sent >= GOAL_RETRY_S:
                self._goal_pub.publish(msg)
                report('no answer from the executor yet: goal sent again')
                sent = last_line = now
            elif now - last_line >= HEARTBEAT_S:
                current = latest.message if latest is not None else 'no status yet'
                report(f'{now - start:7.1f} s  ... {current}')
                last_line = now
        return self._cancel(start, timeout, latest, report)

    def _cancel(self, start: float, timeout: float, latest: Status | None,
                report: Report) -> GoalOutcome:
        """Cancel a goal that ran out of time; the TIMEOUT outcome with its last values."""
        report(f'no terminal state within {timeout:.0f} s: cancelling the goal')
        seen = len(self.statuses)
        try:
            self._call(self._cancel_client, EXECUTOR_CANCEL_SERVICE)
            self._spin_until(lambda: any(executor_state(s).is_terminal
                                         for s in self.statuses[seen:]), SERVICE_TIMEOUT_S)
        except StackError as exc:
            report(f'cancelling failed: {exc}')
        latest = self.statuses[-1] if len(self.statuses) > seen else latest
        reason = f'no terminal state within {timeout:.0f} s'
        wall = time.monotonic() - start
        if latest is None:
            return GoalOutcome(TIMED_OUT, reason, wall_time_s=wall)
        return replace(GoalOutcome.from_status(latest, wall), state=TIMED_OUT, reason=reason)

    def close(self) -> None:
        self._node.destroy_node()
        self._executor.shutdown()
        rclpy.try_shutdown(context=self._context)


def _raise_keyboard_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def interrupt_on_sigterm() -> None:
    """Make SIGTERM end the program the way Ctrl-C does: a KeyboardInterrupt, then cleanup."""
    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)


@contextmanager
def _signals_ignored() -> Iterator[None]:
    """Shield a cleanup from a second Ctrl-C or SIGTERM, so the bag always gets closed."""
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextmanager
def running_stack(scenario: Scenario, log_dir: Path, report: Report, *, real_time_factor: float,
                  disturbance_seed: int | None = None,
                  bag_dir: Path | None = None) -> Iterator[StackClient]:
    """The stack of `scenario` (see `stack_nodes`), up and with a client, for a `with` block.

    Node logs go to `log_dir`. On exit, normal or not, the recorder is stopped first, then
    the client and the other nodes.
    """
    stack = Stack(log_dir)
    client: StackClient | None = None
    try:
        for spec in stack_nodes(scenario, real_time_factor, disturbance_seed, bag_dir):
            try:
                stack.start(spec)
            except FileNotFoundError as exc:  # an executable that was not built
                raise StackError(str(exc)) from None
        report(f"starting {', '.join(stack.processes)} (ROS_DOMAIN_ID {stack.domain_id}, "
               f'logs in {log_dir})')
        client = StackClient(stack)
        client.wait_ready(goal_subscribers=2 if bag_dir is not None else 1)
        report('stack is up')
        yield client
    finally:
        with _signals_ignored():
            if RECORDER in stack.processes:
                time.sleep(RECORDER_SETTLE_S)
                report('stopping the recorder')
                code = stack.stop(RECORDER)
                if code != 0:
                    report(f'{RECORDER} exited with code {code}: see {log_dir}/{RECORDER}.log')
            if client is not None:
                client.close()
            if stack.processes:
                report('stopping the other nodes')
                stack.stop_all()
