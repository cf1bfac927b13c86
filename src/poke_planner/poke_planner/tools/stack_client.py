"""The one client of a running stack: what a user does and sees over ROS, from one process.

`make demo`, `make bench-stack` and every node-level test talk to the stack through a
`StackClient`. It lives in a private rclpy Context without rclpy's signal handlers (so Ctrl-C
and SIGTERM stay with the calling program), in the stack's DDS domain, and:
- records what the stack says: executor, planner and strike statuses, object poses, plans
  (path and poke sequence) and planning graphs (not the joint states: at the pose rate they
  cost a client a tenth of a core, and nothing of a run's outcome is in them);
- acts as a user: goals, cancel, reset, plan requests; and stands in for a node the stack
  does not run (object poses without a sim bridge, strikes without an executor);
- waits only by spinning on a condition with a deadline: `spin_until` says whether the
  condition came true, every `wait_*` and call raises `StackError` when it did not (with what
  was seen and the end of the node logs), and any wait raises it as soon as a process of the
  stack has exited.
"""
from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.msg import Path as PathMsg
from nav_msgs.srv import GetPlan
from rclpy.client import Client
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from poke_interfaces_py.conversions import (
    diagnostic_to_status, float_value, ns_to_stamp, planar_pose_to_pose_stamped,
    pose_stamped_to_planar_pose,
)
from poke_interfaces_py.domain import ExecutorState, PlanarPose, PokeAction, Status, StrikeState
from poke_interfaces_py.names import (
    DIAGNOSTICS_TOPIC, EXECUTOR_CANCEL_SERVICE, EXECUTOR_STATUS_TOPIC, GOAL_TOPIC,
    OBJECT_POSE_TOPIC, PLAN_POKE_SERVICE, PLANNER_GRAPH_TOPIC, PLANNER_PATH_TOPIC,
    PLANNER_POKE_SEQUENCE_TOPIC, PLANNER_STATUS_TOPIC, SIM_RESET_SERVICE, STRIKE_STATUS_TOPIC,
    STRIKE_TOPIC, WORLD_FRAME,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.strike_interface import strike_id_of, strike_state_of, strike_to_msg
from poke_interfaces_py.validation import validate_pose_stamped
from poke_planner.tools.launcher import EXECUTOR, PLANNER, RECORDER, SIM_BRIDGE, NodeSpec, Stack

READY_TIMEOUT_S = 60.0
"""Bound on the stack coming up: processes start twice (venv hook) and load PyBullet."""
SERVICE_TIMEOUT_S = 30.0
"""Bound on one service call; a reset rebuilds the PyBullet world."""
DELIVERY_POSES = 10
"""Object poses (50 Hz) that must arrive after a message before another subscriber of the
same stack, such as the recorder, is taken to have that message too."""
MEMORY = 2000
"""Streamed messages kept per topic (poses, plans, graphs); older ones are
dropped in halves, so a long benchmark's client does not grow without bound."""
LOG_TAIL_LINES = 40


class StackError(RuntimeError):
    """The stack did not come up, a node died or a service did not answer; the text says which."""


def same_number(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def is_about(status: Status, goal: tuple[float, float]) -> bool:
    """Whether an executor status reports on the goal at position `goal`."""
    return (same_number(float_value(status, 'goal_x'), goal[0])
            and same_number(float_value(status, 'goal_y'), goal[1]))


def _decoding_into(statuses: list[Status]) -> Callable[[DiagnosticStatus], None]:
    """A subscription callback that appends each message's Status to `statuses`."""
    return lambda msg: statuses.append(diagnostic_to_status(msg))


def _keeping(items: list) -> Callable[[object], None]:
    """A subscription callback that appends each message to `items`, at most MEMORY of them."""
    return lambda msg: _bounded_append(items, msg)


def _bounded_append(items: list, item: object) -> None:
    items.append(item)
    if len(items) > MEMORY:
        del items[:MEMORY // 2]


class StackClient:
    """A node of this process in the stack's domain (see the module docstring)."""

    def __init__(self, stack: Stack, scenario: Scenario | None = None) -> None:
        self.stack = stack
        self.scenario = scenario
        self.statuses: list[Status] = []  # executor statuses
        self.planner_statuses: list[Status] = []
        self.strike_statuses: list[Status] = []
        self.poses: list[tuple[float, PoseStamped]] = []  # (receipt time, message)
        self.pose: PlanarPose | None = None
        self.pose_count = 0
        self.paths: list[PathMsg] = []
        self.sequences: list[MultiDOFJointTrajectory] = []
        self.graphs: list[MarkerArray] = []
        self.health: list[tuple[float, Status]] = []  # (receipt time, a node's /diagnostics)
        self._goal: tuple[float, float] | None = None
        self.goal_mark = 0
        """Index in `statuses` of the first status received after the last goal was sent."""
        # The rmw reads the discovery range from the environment when the context starts.
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = stack.env['ROS_AUTOMATIC_DISCOVERY_RANGE']
        self.context = Context()
        rclpy.init(context=self.context, domain_id=stack.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('stack_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        node = self.node
        # The goal publisher is created before the cancel client: once a cancel call has
        # been answered, the executor has discovered the goal publisher as well.
        self.goal_pub = node.create_publisher(PoseStamped, GOAL_TOPIC, qos_for(GOAL_TOPIC))
        self.subscriptions = {
            EXECUTOR_STATUS_TOPIC: self._subscribe(DiagnosticStatus, EXECUTOR_STATUS_TOPIC,
                                                   _decoding_into(self.statuses)),
            PLANNER_STATUS_TOPIC: self._subscribe(DiagnosticStatus, PLANNER_STATUS_TOPIC,
                                                  _decoding_into(self.planner_statuses)),
            STRIKE_STATUS_TOPIC: self._subscribe(DiagnosticStatus, STRIKE_STATUS_TOPIC,
                                                 _decoding_into(self.strike_statuses)),
            OBJECT_POSE_TOPIC: self._subscribe(PoseStamped, OBJECT_POSE_TOPIC, self._on_pose),
            PLANNER_PATH_TOPIC: self._subscribe(PathMsg, PLANNER_PATH_TOPIC, _keeping(self.paths)),
            PLANNER_POKE_SEQUENCE_TOPIC: self._subscribe(
                MultiDOFJointTrajectory, PLANNER_POKE_SEQUENCE_TOPIC, _keeping(self.sequences)),
            PLANNER_GRAPH_TOPIC: self._subscribe(MarkerArray, PLANNER_GRAPH_TOPIC,
                                                 _keeping(self.graphs)),
            DIAGNOSTICS_TOPIC: self._subscribe(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                               self._on_health),
        }
        self.plan_client = node.create_client(GetPlan, PLAN_POKE_SERVICE)
        self.reset_client = node.create_client(Trigger, SIM_RESET_SERVICE)
        self.cancel_client = node.create_client(Trigger, EXECUTOR_CANCEL_SERVICE)
        # Stand-ins for nodes the stack does not run: a tracker, an executor's strikes.
        self.pose_pub = None if SIM_BRIDGE in stack.processes else node.create_publisher(
            PoseStamped, OBJECT_POSE_TOPIC, qos_for(OBJECT_POSE_TOPIC))
        self.strike_pub = None if EXECUTOR in stack.processes else node.create_publisher(
            MultiDOFJointTrajectory, STRIKE_TOPIC, qos_for(STRIKE_TOPIC))

    def _subscribe(self, kind: type, topic: str, callback: Callable[[Any], None]) -> Any:
        return self.node.create_subscription(kind, topic, callback, qos_for(topic))

    def _on_health(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            _bounded_append(self.health, (time.monotonic(), diagnostic_to_status(status)))

    def health_of(self, node_name: str, since: float = 0.0) -> list[Status]:
        """The /diagnostics statuses of one node received after the monotonic `since`."""
        return [s for t, s in self.health if t >= since and s.name == node_name]

    def _on_pose(self, msg: PoseStamped) -> None:
        _bounded_append(self.poses, (time.monotonic(), msg))
        self.pose = pose_stamped_to_planar_pose(msg)
        self.pose_count += 1

    # --- waiting ---------------------------------------------------------------------------
    def logs(self) -> str:
        """The end of every node's log, for error messages."""
        return self.stack.log_tails(LOG_TAIL_LINES)

    def spin_until(self, condition: Callable[[], bool],
                   timeout: float = SERVICE_TIMEOUT_S) -> bool:
        """Spin until `condition()`; False after `timeout` s; StackError if a node exited."""
        deadline = time.monotonic() + timeout
        while not condition():
            dead = {n: p.returncode for n, p in self.stack.processes.items()
                    if p.poll() is not None}
            if dead:
                raise StackError(f'stack process(es) exited: {dead}\n{self.logs()}')
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def wait_ready(self, timeout: float = READY_TIMEOUT_S) -> None:
        """Until every node of the stack is up and matched with this client."""
        checks = readiness_checks(self)
        if not self.spin_until(lambda: all(check() for check in checks.values()), timeout):
            missing = [what for what, check in checks.items() if not check()]
            raise StackError(f'the stack did not come up within {timeout:.0f} s: no '
                             + ', no '.join(missing) + f'\n{self.logs()}')
        if EXECUTOR in self.stack.processes:
            self.cancel()  # a round trip: see the comment at the goal publisher

    def let_subscribers_catch_up(self) -> None:
        """Spin until DELIVERY_POSES more object poses arrived (see DELIVERY_POSES)."""
        target = self.pose_count + DELIVERY_POSES
        if not self.spin_until(lambda: self.pose_count >= target, SERVICE_TIMEOUT_S):
            raise StackError(f'no object poses for {SERVICE_TIMEOUT_S:g} s')

    def call(self, client: Client, request: Any, what: str,
             timeout: float = SERVICE_TIMEOUT_S) -> Any:
        """The response to one service call; StackError if none arrives within `timeout`."""
        future = client.call_async(request)
        if not self.spin_until(future.done, timeout):
            client.remove_pending_request(future)
            raise StackError(f'{what} did not answer within {timeout:g} s\n{self.logs()}')
        return future.result()

    # --- the sim bridge (the arm driver and tracker) ----------------------------------------
    def reset(self) -> Trigger.Response:
        """One /poke_sim/reset call, as it is answered."""
        return self.call(self.reset_client, Trigger.Request(), SIM_RESET_SERVICE)

    def reset_sim(self) -> str:
        """Put the object back at the scenario start once the arm is free (a refused reset is
        asked again: the arm may still finish a strike), and let every node see the new run."""
        deadline = time.monotonic() + SERVICE_TIMEOUT_S
        while not (response := self.reset()).success:
            if time.monotonic() > deadline:
                raise StackError(f'{SIM_RESET_SERVICE} refused: {response.message}')
            self.executor.spin_once(timeout_sec=0.1)  # the arm is still busy: ask again soon
        start = self.scenario.object.start
        if not self.spin_until(lambda: self.pose is not None
                               and self.pose.distance_to(start) < 0.01, SERVICE_TIMEOUT_S):
            raise StackError(f'the object is not back at the start after {SIM_RESET_SERVICE}')
        self.let_subscribers_catch_up()
        return response.message

    def latest_pose(self) -> PlanarPose:
        return validate_pose_stamped(self.poses[-1][1])

    def wait_pose_near(self, pose: PlanarPose, tolerance: float,
                       timeout: float = SERVICE_TIMEOUT_S) -> PlanarPose:
        """The first newly received pose within `tolerance` of `pose`."""
        self.poses.clear()
        if not self.spin_until(lambda: bool(self.poses)
                               and self.latest_pose().distance_to(pose) < tolerance, timeout):
            raise StackError(f'object never at {pose}; last seen '
                             f'{self.poses and self.latest_pose()}')
        return self.latest_pose()

    def send(self, msg: MultiDOFJointTrajectory) -> int:
        """Publish a strike command with a fresh stamp; its strike_id."""
        strike_id = time.time_ns()
        msg.header.stamp = ns_to_stamp(strike_id)
        self.strike_pub.publish(msg)
        return strike_id

    def strike(self, action: PokeAction) -> int:
        return self.send(strike_to_msg(action, ns_to_stamp(0)))

    def reports(self, strike_id: int) -> list[Status]:
        return [s for s in self.strike_statuses if strike_id_of(s) == strike_id]

    def states(self, strike_id: int) -> list[StrikeState]:
        return [strike_state_of(s) for s in self.reports(strike_id)]

    def wait_terminal(self, strike_id: int, timeout: float = SERVICE_TIMEOUT_S) -> Status:
        """The terminal status of a strike."""
        if not self.spin_until(lambda: any(s.is_terminal for s in self.states(strike_id)),
                               timeout):
            raise StackError(f'no terminal status for strike {strike_id}: '
                             f'{self.states(strike_id)}')
        return self.reports(strike_id)[-1]

    # --- the planner --------------------------------------------------------------------------
    def call_plans(self, requests: list[GetPlan.Request], timeout: float
                   ) -> tuple[list[GetPlan.Response], list[Status]]:
        """Send all plan requests at once; their responses and the statuses they caused."""
        first = len(self.planner_statuses)
        futures = [self.plan_client.call_async(r) for r in requests]
        if not self.spin_until(lambda: all(f.done() for f in futures)
                               and len(self.planner_statuses) >= first + len(futures), timeout):
            raise StackError(f'no answer to {len(requests)} plan request(s) within '
                             f'{timeout:g} s\n{self.logs()}')
        return [f.result() for f in futures], self.planner_statuses[first:]

    def call_plan(self, request: GetPlan.Request, timeout: float
                  ) -> tuple[GetPlan.Response, Status]:
        """One plan request: its response and its status."""
        [response], [status] = self.call_plans([request], timeout)
        return response, status

    # --- the executor -------------------------------------------------------------------------
    def publish_goal(self, x: float, y: float, yaw: float = 0.0, frame: str = WORLD_FRAME,
                     orientation: Quaternion | None = None) -> PoseStamped:
        """Send a goal; `orientation` replaces its yaw quaternion (to break it on purpose)."""
        msg = planar_pose_to_pose_stamped(PlanarPose(x, y, yaw), Time(),
                                          self.scenario.object.half_height, frame)
        if orientation is not None:
            msg.pose.orientation = orientation
        self._goal, self.goal_mark = (x, y), len(self.statuses)
        self.goal_pub.publish(msg)
        return msg

    def publish_scenario_goal(self) -> PoseStamped:
        return self.publish_goal(*self.scenario.goal.position)

    def cancel(self) -> Trigger.Response:
        return self.call(self.cancel_client, Trigger.Request(), EXECUTOR_CANCEL_SERVICE)

    def status_about(self, predicate: Callable[[Status], bool],
                     goal: tuple[float, float] | None = None) -> Status | None:
        """The first executor status about `goal` (default: the last goal sent) satisfying
        `predicate`, among those received since that goal was sent."""
        goal = self._goal if goal is None else goal
        return next((s for s in self.statuses[self.goal_mark:]
                     if is_about(s, goal) and predicate(s)), None)

    def wait_for_status(self, predicate: Callable[[Status], bool], timeout: float,
                        goal: tuple[float, float] | None = None) -> Status:
        """`status_about(predicate, goal)` once it exists."""
        if not self.spin_until(lambda: self.status_about(predicate, goal) is not None, timeout):
            seen = [(s.message, s.values.get('reason')) for s in self.statuses[self.goal_mark:]]
            raise StackError(f'no such executor status within {timeout:g} s; seen: {seen}\n'
                             f'{self.logs()}')
        return self.status_about(predicate, goal)

    def wait_for_state(self, state: ExecutorState, timeout: float,
                       goal: tuple[float, float] | None = None) -> Status:
        return self.wait_for_status(lambda s: s.message == state.value, timeout, goal)

    def wait_for_terminal_status(self, timeout: float,
                                 goal: tuple[float, float] | None = None) -> Status:
        """The terminal status of `goal` (default: the last goal sent)."""
        return self.wait_for_status(lambda s: ExecutorState(s.message).is_terminal, timeout,
                                    goal)

    # --- processes ----------------------------------------------------------------------------
    def restart(self, name: str) -> None:
        """Start a node of the stack again (after `stack.kill`) and wait until all is up."""
        self.stack.start(self.stack.started[name], name)
        self.pose_count = 0
        self.wait_ready()

    def start_recorder(self, bag_dir: Path) -> None:
        """Record every topic of the stack into `bag_dir` from now on, on the sim bridge's
        timeline (use_sim_time, as `stack_session.stack_nodes` starts the recorder)."""
        self.stack.start(NodeSpec('poke_planner', RECORDER,
                                  parameters={'output': str(bag_dir), 'use_sim_time': True}),
                         RECORDER)
        self.wait_ready()

    def stop_recorder(self) -> int | None:
        """Stop the recorder (SIGINT: it closes the bag); its exit code."""
        return self.stack.stop(RECORDER)

    def close(self) -> None:
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)


def readiness_checks(client: StackClient) -> dict[str, Callable[[], bool]]:
    """What shows that each node of the client's stack is up, by what to say if it is not."""
    running = client.stack.processes
    checks: dict[str, Callable[[], bool]] = {}
    if SIM_BRIDGE in running:
        checks[f'poses on {OBJECT_POSE_TOPIC}'] = lambda: client.pose_count > 0
        checks[f'the {SIM_RESET_SERVICE} service'] = client.reset_client.service_is_ready
    if PLANNER in running:
        checks[f'the {PLAN_POKE_SERVICE} service'] = client.plan_client.service_is_ready
    if PLANNER in running and SIM_BRIDGE not in running:
        checks['the planner matched with this client'] = lambda: (
            client.pose_pub.get_subscription_count() > 0 and all(
                client.subscriptions[t].get_publisher_count() > 0 for t in (
                    PLANNER_STATUS_TOPIC, PLANNER_PATH_TOPIC, PLANNER_POKE_SEQUENCE_TOPIC,
                    PLANNER_GRAPH_TOPIC)))
    if SIM_BRIDGE in running and EXECUTOR not in running:
        checks['the sim bridge matched with this client'] = lambda: (
            client.strike_pub.get_subscription_count() > 0
            and client.subscriptions[STRIKE_STATUS_TOPIC].get_publisher_count() > 0)
    if RECORDER in running:
        stored = [name for name in (SIM_BRIDGE, PLANNER, EXECUTOR) if name in running]
        checks[f"the parameters of {', '.join(stored) or 'no node'} in the recorder's bag"] = \
            lambda: recorder_stored(client, stored)
    if EXECUTOR in running:
        subscribers = 2 if RECORDER in running else 1
        checks['an executor status'] = lambda: bool(client.statuses)
        checks[f'{subscribers} subscriber(s) of {GOAL_TOPIC}'] = \
            lambda: client.goal_pub.get_subscription_count() >= subscribers
        checks[f'the {EXECUTOR_CANCEL_SERVICE} service'] = client.cancel_client.service_is_ready
    return checks


def recorder_stored(client: StackClient, nodes: list[str]) -> bool:
    """Whether the recorder's latest health says its bag holds the parameters of `nodes`."""
    health = client.health_of(RECORDER)
    stored = health[-1].values.get('parameters_of', '').split(',') if health else []
    return bool(health) and all(f'/{name}' in stored for name in nodes)
