"""One running stack and one goal at a time: the shared core of `demo` and `stack_benchmark`.

`running_stack` starts the installed nodes of a scenario as separate processes (through
`launcher.Stack`, in their own DDS domain): optionally recorder_node first, so the bag holds
the whole run, then sim_bridge_node, planner_node and executor_node with their parameter
files from config/. It yields the stack's `StackClient` once the stack is up (with a
recorder: once the recorder's health says its bag holds every node's parameters, and so the
scenario) and, on the way out, stops the recorder first (SIGINT, so the bag is closed) and
then the other nodes.

`run_goal` publishes a scenario's goal on /poke/goal, reports progress as the executor's
status about that goal changes (plus a heartbeat), and returns the outcome once the executor
reaches a terminal state, or cancels the goal when the time is up.
"""
from __future__ import annotations

import math
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

from rclpy.duration import Duration

from poke_interfaces_py.conversions import float_value, int_value
from poke_interfaces_py.domain import ExecutorState, Status
from poke_interfaces_py.names import EXECUTOR_STATUS_TOPIC, GOAL_TOPIC
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.validation import ContractError
from poke_planner.tools import launcher
from poke_planner.tools.launcher import EXECUTOR, PLANNER, RECORDER, SIM_BRIDGE, NodeSpec, Stack
from poke_planner.tools.stack_client import (
    SERVICE_TIMEOUT_S, StackClient, StackError, is_about,
)

Report = Callable[[str], None]

GOAL_RETRY_S = 3.0
"""A goal the executor has not answered within this long is sent again if a reader has not
acknowledged it: a volatile sample published right after discovery can miss a reader that
has not matched it on its side yet. One that arrived is not sent again, since every goal
preempts the one before: the executor says nothing about a goal until it has started it, and
its first goal waits for its object estimator (its first status came 14 s late in a fresh
clone on a loaded machine, and the copies sent meanwhile canceled the goal)."""
HEARTBEAT_S = 5.0
TIMED_OUT = 'TIMEOUT'
"""`GoalOutcome.state` when no terminal executor state arrived in time."""


def params_file(package: str, name: str) -> Path:
    """`launcher.params_file`, its absence a StackError (what the stack's users catch)."""
    try:
        return launcher.params_file(package, name)
    except FileNotFoundError as exc:
        raise StackError(str(exc)) from None


Overrides = dict[str, dict[str, object]]
"""Parameters by node name (SIM_BRIDGE, PLANNER, EXECUTOR) on top of the config/ files."""


def stack_nodes(scenario: Scenario, real_time_factor: float,
                disturbance_seed: int | None = None,
                bag_dir: Path | None = None, overrides: Overrides | None = None, *,
                use_sim_time: bool = True) -> list[NodeSpec]:
    """The nodes of one stack in start order: the recorder (if `bag_dir`) first.

    Sim bridge and planner load the scenario's own file; the executor tests success against
    the scenario's goal tolerance. `disturbance_seed` not None enables the sim bridge's
    disturbance with that seed; `use_sim_time` (the default) puts the nodes other than the sim
    bridge on its /clock: the sim bridge stamps everything with simulated time, so their
    stamps and a bag's timeline are the simulated ones, also when it runs faster than the wall
    (real_time_factor 0); without it the executor would take every pose for a stale one.
    `overrides` adds or replaces parameters of any node.
    This is the one list of the stack's nodes: `running_stack` and poke_stack.launch.py
    start what it returns.
    """
    overrides = overrides or {}
    clock = {'use_sim_time': True} if use_sim_time else {}
    sim_parameters: dict[str, object] = {'scenario': scenario.source,
                                         'real_time_factor': float(real_time_factor)}
    if disturbance_seed is not None:
        sim_parameters.update({'disturbance.enabled': True, 'disturbance.seed': disturbance_seed})
    nodes = [
        NodeSpec('poke_sim_bridge', SIM_BRIDGE,
                 [str(params_file('poke_sim_bridge', 'sim_bridge'))],
                 {**sim_parameters, **overrides.get(SIM_BRIDGE, {})}),
        NodeSpec('poke_planner', PLANNER, [str(params_file('poke_planner', 'planner'))],
                 {'scenario': scenario.source, **clock, **overrides.get(PLANNER, {})}),
        NodeSpec('poke_planner', EXECUTOR, [str(params_file('poke_planner', 'executor'))],
                 {'goal_tolerance': float(scenario.goal.tolerance), **clock,
                  **overrides.get(EXECUTOR, {})}),
    ]
    if bag_dir is not None:
        nodes.insert(0, NodeSpec('poke_planner', RECORDER,
                                 parameters={'output': str(bag_dir), **clock}))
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
    failure: str = ''  # FailureCause value of a FAILED goal
    initial_planning_s: float = math.nan  # planning time before the first poke
    friction_after: tuple[float, ...] = ()  # friction_estimate after poke 1, 2, ...
    strike_frictions: tuple[float, ...] = ()  # the sim's friction in poke 1, 2, ...

    @classmethod
    def from_status(cls, status: Status, wall_time_s: float,
                    history: Sequence[Status] = (),
                    strikes: Sequence[Status] = ()) -> GoalOutcome:
        """The outcome a status reports; task time is planning + execution if not given.
        `history`, the goal's statuses up to it, gives the first plan's time and the friction
        estimate after every poke; `strikes`, the goal's strike statuses, the friction each
        executed poke met (a simulated arm's `sim_friction`)."""
        planning = float_value(status, 'planning_time_s')
        execution = float_value(status, 'execution_time_s')
        executing = next((s for s in history if s.message == ExecutorState.EXECUTING.value), None)
        after: dict[int, float] = {}
        for earlier in history:
            pokes = int_value(earlier, 'pokes_executed')
            if pokes > 0 and pokes not in after:
                after[pokes] = _optional_float(earlier, 'friction_estimate', math.nan)
        return cls(state=status.message, reason=status.values.get('reason', ''),
                   pokes_executed=int_value(status, 'pokes_executed'),
                   replans=int_value(status, 'replans'), planning_time_s=planning,
                   execution_time_s=execution,
                   task_time_s=_optional_float(status, 'task_time_s', planning + execution),
                   position_error_m=float_value(status, 'position_error_m'),
                   goal_distance_m=_optional_float(status, 'goal_distance_m', math.nan),
                   wall_time_s=wall_time_s, failure=status.values.get('failure', ''),
                   initial_planning_s=(float_value(executing, 'planning_time_s')
                                       if executing is not None else math.nan),
                   friction_after=tuple(after[k] for k in sorted(after)),
                   strike_frictions=tuple(float_value(s, 'sim_friction') for s in strikes
                                          if 'sim_friction' in s.values))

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


def run_goal(client: StackClient, timeout: float, report: Report) -> GoalOutcome:
    """Send the scenario's goal and wait for its terminal state; cancel after `timeout` s.

    Progress goes to `report`: a line per executor status change about this goal, a
    heartbeat every HEARTBEAT_S without one. A goal the executor has not answered within
    GOAL_RETRY_S, and that a reader has not acknowledged, is sent again.
    """
    start = time.monotonic()
    deadline = start + timeout
    strike_mark = len(client.strike_statuses)
    msg = client.publish_scenario_goal()
    goal = (msg.pose.position.x, msg.pose.position.y)
    report(f'goal ({goal[0]:.3f}, {goal[1]:.3f}) sent on {GOAL_TOPIC}')
    sent = last_line = start
    latest: Status | None = None
    reported = 0
    while time.monotonic() < deadline:
        client.spin_until(lambda: False, 0.05)
        now = time.monotonic()
        about = [s for s in client.statuses[client.goal_mark:] if is_about(s, goal)]
        for status in about[reported:]:
            report(_progress_line(now - start, status))
            last_line, latest = now, status
            if executor_state(status).is_terminal:
                return GoalOutcome.from_status(status, now - start, about,
                                               client.strike_statuses[strike_mark:])
        reported = len(about)
        if latest is None and now - sent >= GOAL_RETRY_S \
                and not client.goal_pub.wait_for_all_acked(Duration()):  # at once, no wait
            client.goal_pub.publish(msg)
            report('no answer from the executor yet: goal sent again')
            sent = last_line = now
        elif now - last_line >= HEARTBEAT_S:
            current = latest.message if latest is not None else 'no status yet'
            report(f'{now - start:7.1f} s  ... {current}')
            last_line = now
    return _cancel(client, start, timeout, latest, report)


def _cancel(client: StackClient, start: float, timeout: float, latest: Status | None,
            report: Report) -> GoalOutcome:
    """Cancel a goal that ran out of time; the TIMEOUT outcome with its last values."""
    report(f'no terminal state within {timeout:.0f} s: cancelling the goal')
    try:
        client.cancel()
        latest = client.wait_for_terminal_status(SERVICE_TIMEOUT_S)
    except StackError as exc:
        report(f'cancelling failed: {exc}')
    reason = f'no terminal state within {timeout:.0f} s'
    wall = time.monotonic() - start
    if latest is None:
        return GoalOutcome(TIMED_OUT, reason, wall_time_s=wall)
    return replace(GoalOutcome.from_status(latest, wall), state=TIMED_OUT, reason=reason)


def _raise_keyboard_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def interrupt_on_sigterm() -> None:
    """Make SIGINT and SIGTERM end the program the way Ctrl-C does: a KeyboardInterrupt, then
    cleanup. SIGINT too, because a shell starts a background job with SIGINT ignored, and
    Python then keeps ignoring it: `kill -INT` of a sweep run with `&` would do nothing."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _raise_keyboard_interrupt)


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
                  disturbance_seed: int | None = None, bag_dir: Path | None = None,
                  overrides: Overrides | None = None) -> Iterator[StackClient]:
    """The stack of `scenario` (see `stack_nodes`), up and with a client, for a `with` block.

    Node logs go to `log_dir`. On exit, normal or not, the recorder is stopped first, then
    the client and the other nodes.
    """
    stack = Stack(log_dir)
    client: StackClient | None = None
    try:
        for spec in stack_nodes(scenario, real_time_factor, disturbance_seed, bag_dir, overrides):
            try:
                stack.start(spec)
            except FileNotFoundError as exc:  # an executable that was not built
                raise StackError(str(exc)) from None
        report(f"starting {', '.join(stack.processes)} (ROS_DOMAIN_ID {stack.domain_id}, "
               f'logs in {log_dir})')
        client = StackClient(stack, scenario)
        client.wait_ready()
        report('stack is up')
        yield client
    finally:
        with _signals_ignored():
            if RECORDER in stack.processes:
                if client is not None:  # messages on their way to the recorder arrive first
                    try:
                        client.let_subscribers_catch_up()
                    except StackError:  # a node has died: nothing more is on its way
                        pass
                report('stopping the recorder')
                code = stack.stop(RECORDER)
                if code != 0:
                    report(f'{RECORDER} exited with code {code}: see {log_dir}/{RECORDER}.log')
            if client is not None:
                client.close()
            if stack.processes:
                report('stopping the other nodes')
                stack.stop_all()
