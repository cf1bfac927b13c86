"""Fixtures of the workspace-level tests: the installed stack and a client node in its domain.

A `StackHarness` starts sim_bridge_node, planner_node and executor_node (and recorder_node
on request) as separate processes from the colcon install directory through
`stack_launcher.Stack`, with the parameter files of config/ plus test overrides, in a DDS
domain of its own. Its client node lives in a private rclpy Context without signal
handlers. Every wait spins the client with a deadline until a condition holds and fails
the test, with the node logs, if a process of the stack dies meanwhile.

- `stack` (module scope): scenario s1, shared by a module's tests; a test that needs the
  world at the scenario start calls `reset_sim()` first.
- `start_stack(**options)`: a stack of the test's own (another scenario, the disturbance
  model on), stopped at the end of the test.
`start_recorder(bag_dir)` adds recorder_node to a running stack.
"""
from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.srv import GetPlan
from rclpy.client import Client
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger

from poke_interfaces_py.conversions import (
    diagnostic_to_status, float_value, planar_pose_to_pose_stamped, pose_stamped_to_planar_pose,
)
from poke_interfaces_py.domain import ExecutorState, PlanarPose, Status
from poke_interfaces_py.names import (
    EXECUTOR_CANCEL_SERVICE, EXECUTOR_STATUS_TOPIC, GOAL_TOPIC, OBJECT_POSE_TOPIC,
    PLAN_POKE_SERVICE, SIM_RESET_SERVICE, WORLD_FRAME,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.stack_launcher import NodeSpec, Stack, isolated_domain_id

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
READY_TIMEOUT_S = 60.0
"""Bound on a stack coming up: each process starts twice (venv hook) and loads PyBullet."""
SERVICE_TIMEOUT_S = 30.0
"""Bound on one service call; a reset rebuilds the PyBullet world."""
DELIVERY_POSES = 10
"""Object poses (50 Hz) that must arrive after a message before another subscriber of the
same stack, such as the recorder, is taken to have that message too."""
LOG_TAIL_LINES = 40
SIM_BRIDGE, PLANNER, EXECUTOR, RECORDER = (
    'sim_bridge_node', 'planner_node', 'executor_node', 'recorder_node')

_domain_offsets = itertools.count()


def next_domain_id() -> int:
    """A domain per stack of this test process, so that stacks alive at once do not mix."""
    return (isolated_domain_id() - 1 + 7 * next(_domain_offsets)) % 100 + 1


def node_specs(scenario: str, sim: dict[str, Any], planner: dict[str, Any],
               executor: dict[str, Any]) -> dict[str, NodeSpec]:
    """The stack's nodes with the config/ files and the tests' defaults plus overrides.

    Defaults: strikes as fast as the physics runs, a 60 s planning budget, a 3 s driver
    timeout (so a dead sim bridge is noticed quickly).
    """
    return {
        SIM_BRIDGE: NodeSpec('poke_sim_bridge', SIM_BRIDGE, [str(CONFIG_DIR / 'sim_bridge.yaml')],
                             {'scenario': scenario, 'real_time_factor': 0.0, **sim}),
        PLANNER: NodeSpec('poke_planner', PLANNER, [str(CONFIG_DIR / 'planner.yaml')],
                          {'scenario': scenario, 'time_budget_s': 60.0, **planner}),
        EXECUTOR: NodeSpec('poke_planner', EXECUTOR, [str(CONFIG_DIR / 'executor.yaml')],
                           {'driver_timeout_s': 3.0, **executor}),
    }


def same_number(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


class StackHarness:
    """The stack's processes and a client node: goals, cancel, reset, executor statuses."""

    def __init__(self, log_dir: Path, scenario: str = 's1', sim: dict[str, Any] | None = None,
                 planner: dict[str, Any] | None = None,
                 executor: dict[str, Any] | None = None) -> None:
        self.scenario = load_scenario(scenario)
        self.specs = node_specs(scenario, sim or {}, planner or {}, executor or {})
        self.stack = Stack(log_dir, domain_id=next_domain_id())
        self.domain_id = self.stack.domain_id
        self.statuses: list[Status] = []
        self.pose: PlanarPose | None = None
        self.pose_count = 0
        self._goal: tuple[float, float] | None = None
        self._goal_mark = 0
        self.context = Context()
        try:
            for name, spec in self.specs.items():
                self.stack.start(spec, name)
            rclpy.init(context=self.context, domain_id=self.domain_id,
                       signal_handler_options=SignalHandlerOptions.NO)
            self.node = rclpy.create_node('stack_test_client', context=self.context)
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
            # The goal publisher is created before the cancel client: once a cancel call has
            # been answered, the executor has discovered the goal publisher as well.
            self.goal_pub = self.node.create_publisher(PoseStamped, GOAL_TOPIC,
                                                       qos_for(GOAL_TOPIC))
            self.status_sub = self.node.create_subscription(
                DiagnosticStatus, EXECUTOR_STATUS_TOPIC,
                lambda msg: self.statuses.append(diagnostic_to_status(msg)),
                qos_for(EXECUTOR_STATUS_TOPIC))
            self.node.create_subscription(PoseStamped, OBJECT_POSE_TOPIC, self._on_pose,
                                          qos_for(OBJECT_POSE_TOPIC))
            self.plan_client = self.node.create_client(GetPlan, PLAN_POKE_SERVICE)
            self.reset_client = self.node.create_client(Trigger, SIM_RESET_SERVICE)
            self.cancel_client = self.node.create_client(Trigger, EXECUTOR_CANCEL_SERVICE)
            self.wait_until_ready()
        except BaseException:
            self.close()
            raise

    def _on_pose(self, msg: PoseStamped) -> None:
        self.pose = pose_stamped_to_planar_pose(msg)
        self.pose_count += 1

    # --- waiting ---------------------------------------------------------------------------
    def logs(self) -> str:
        """The end of every node's log, for failure messages."""
        parts = []
        for name in self.specs:
            path = self.stack.log_dir / f'{name}.log'
            if path.exists():
                tail = path.read_text(errors='replace').splitlines()[-LOG_TAIL_LINES:]
                parts.append(f'--- {name} ---\n' + '\n'.join(tail))
        return '\n'.join(parts)

    def spin_until(self, condition: Callable[[], bool], timeout: float) -> bool:
        """Spin the client until `condition()`; False after `timeout` s; fail if a node died."""
        deadline = time.monotonic() + timeout
        while not condition():
            dead = {n: p.returncode for n, p in self.stack.processes.items()
                    if p.poll() is not None}
            if dead:
                pytest.fail(f'stack process(es) exited: {dead}\n{self.logs()}')
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def wait_until_ready(self) -> None:
        """Until poses flow, every service answers and the executor has found this client."""
        subscribers = 2 if RECORDER in self.stack.processes else 1
        ready = self.spin_until(
            lambda: self.pose_count > 0 and bool(self.statuses)
            and self.goal_pub.get_subscription_count() >= subscribers
            and all(c.service_is_ready() for c in (self.plan_client, self.reset_client,
                                                   self.cancel_client)),
            READY_TIMEOUT_S)
        assert ready, f'the stack did not come up in {READY_TIMEOUT_S:g} s\n{self.logs()}'
        self.cancel()  # a round trip: see the comment at the goal publisher

    def call(self, client: Client, what: str) -> Trigger.Response:
        future = client.call_async(Trigger.Request())
        if not self.spin_until(future.done, SERVICE_TIMEOUT_S):
            client.remove_pending_request(future)
            pytest.fail(f'{what} did not answer within {SERVICE_TIMEOUT_S:g} s\n{self.logs()}')
        return future.result()

    # --- the user's actions ----------------------------------------------------------------
    def publish_goal(self, x: float, y: float, yaw: float = 0.0, frame: str = WORLD_FRAME,
                     orientation: Quaternion | None = None) -> PoseStamped:
        """Send a goal; `orientation` replaces its yaw quaternion (to break it on purpose)."""
        msg = planar_pose_to_pose_stamped(PlanarPose(x, y, yaw), Time(),
                                          self.scenario.object.half_height, frame)
        if orientation is not None:
            msg.pose.orientation = orientation
        self._goal, self._goal_mark = (x, y), len(self.statuses)
        self.goal_pub.publish(msg)
        return msg

    def publish_scenario_goal(self) -> PoseStamped:
        return self.publish_goal(*self.scenario.goal.position)

    def cancel(self) -> Trigger.Response:
        return self.call(self.cancel_client, EXECUTOR_CANCEL_SERVICE)

    def reset_sim(self) -> None:
        """Put the object back at the scenario start, once the arm has finished its strike."""
        deadline = time.monotonic() + SERVICE_TIMEOUT_S
        while not (response := self.call(self.reset_client, SIM_RESET_SERVICE)).success:
            assert response.message.startswith('busy') and time.monotonic() < deadline, \
                f'{SIM_RESET_SERVICE} refused: {response.message}'
            self.executor.spin_once(timeout_sec=0.1)  # the arm is still busy: ask again soon
        start = self.scenario.object.start
        assert self.spin_until(lambda: self.pose is not None
                               and self.pose.distance_to(start) < 0.01, SERVICE_TIMEOUT_S)

    # --- what the executor says ------------------------------------------------------------
    def wait_for_status(self, predicate: Callable[[Status], bool], timeout: float,
                        goal: tuple[float, float] | None = None) -> Status:
        """The first status about `goal` (default: the last goal sent) satisfying `predicate`,
        among those received since that goal was sent."""
        goal = self._goal if goal is None else goal
        index = self._goal_mark

        def found() -> Status | None:
            return next((s for s in self.statuses[index:]
                         if same_number(float_value(s, 'goal_x'), goal[0])
                         and same_number(float_value(s, 'goal_y'), goal[1]) and predicate(s)),
                        None)

        if not self.spin_until(lambda: found() is not None, timeout):
            seen = [(s.message, s.values.get('reason')) for s in self.statuses[index:]]
            pytest.fail(f'no such executor status within {timeout:g} s; seen: {seen}\n'
                        f'{self.logs()}')
        return found()

    def wait_for_state(self, state: ExecutorState, timeout: float,
                       goal: tuple[float, float] | None = None) -> Status:
        return self.wait_for_status(lambda s: s.message == state.value, timeout, goal)

    def wait_for_terminal_status(self, timeout: float,
                                 goal: tuple[float, float] | None = None) -> Status:
        """The terminal status of `goal` (default: the last goal sent)."""
        return self.wait_for_status(lambda s: ExecutorState(s.message).is_terminal, timeout, goal)

    def let_subscribers_catch_up(self) -> None:
        """Spin until DELIVERY_POSES more object poses arrived (see DELIVERY_POSES)."""
        target = self.pose_count + DELIVERY_POSES
        assert self.spin_until(lambda: self.pose_count >= target, SERVICE_TIMEOUT_S)

    # --- processes -------------------------------------------------------------------------
    def restart(self, name: str) -> None:
        """Start a node of the stack again (after `stack.kill`) and wait until all is up."""
        self.stack.start(self.specs[name], name)
        self.pose_count = 0
        self.wait_until_ready()

    def start_recorder(self, bag_dir: Path) -> None:
        """Record every topic of the stack into `bag_dir` from now on."""
        self.specs[RECORDER] = NodeSpec('poke_planner', RECORDER,
                                        parameters={'output': str(bag_dir)})
        self.stack.start(self.specs[RECORDER], RECORDER)
        self.wait_until_ready()

    def stop_recorder(self) -> int | None:
        """Stop the recorder (SIGINT: it closes the bag); its exit code."""
        return self.stack.stop(RECORDER)

    def close(self) -> None:
        """Stop the recorder first (its bag gets closed), then the client and the rest."""
        if RECORDER in self.stack.processes:
            self.stop_recorder()
        node = getattr(self, 'node', None)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.stack.stop_all()


@pytest.fixture(scope='session', autouse=True)
def ros_environment(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Localhost discovery for the client (read by the rmw when a context starts) and a
    PokeRRT* cache inside the test run, set before any stack or context exists."""
    patch = pytest.MonkeyPatch()
    patch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    patch.setenv('POKERRT_CACHE_DIR', str(tmp_path_factory.mktemp('pokerrt-cache')))
    yield
    patch.undo()


@pytest.fixture(scope='module')
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[StackHarness]:
    """The s1 stack shared by the tests of a module."""
    harness = StackHarness(tmp_path_factory.mktemp('stack-s1'))
    yield harness
    harness.close()


@pytest.fixture
def start_stack(tmp_path: Path) -> Iterator[Callable[..., StackHarness]]:
    """Start a stack of the test's own: `start_stack(scenario=..., sim=..., executor=...)`."""
    started: list[StackHarness] = []

    def start(**options: Any) -> StackHarness:
        started.append(StackHarness(tmp_path / f'stack-{len(started)}', **options))
        return started[-1]

    yield start
    for harness in started:
        harness.close()
