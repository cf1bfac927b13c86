"""planner_node over ROS: the installed executable in its own process, a client node here.

Each harness runs `planner_node` (with the installed config/planner.yaml and a short time
budget) through `launcher.Stack` in its own DDS domain, and talks to it through the stack
client (`tools.stack_client`, in a private rclpy Context), which stands in for the tracker.
Waiting is always `spin_once` in a loop bounded by a deadline, on a condition. Scenario s1; its requests plan in about a second.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import yaml
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from visualization_msgs.msg import Marker

from poke_interfaces_py.conversions import (
    float_value, int_value, path_to_poses, planar_pose_to_pose_stamped, poke_sequence_to_actions,
    stamp_to_ns,
)
from poke_interfaces_py.domain import PlanarPose, PlanResult, Status
from poke_interfaces_py.names import OBJECT_POSE_TOPIC, PLANNER_STATUS_KEYS, WORLD_FRAME
from poke_interfaces_py.reasons import PLANNER_BUSY as BUSY_REASON
from poke_interfaces_py.reasons import PLANNER_NO_POSE as NO_POSE_REASON
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.nodes.planner_node import parameter_defaults
from poke_planner.tools.launcher import PLANNER, NodeSpec, Stack
from poke_planner.tools.stack_client import StackClient

pytestmark = pytest.mark.stack

PARAMS_FILE = Path(__file__).resolve().parents[1] / 'config' / 'planner.yaml'
SCENARIO = load_scenario('s1')
HALF_HEIGHT = SCENARIO.object.half_height
START = SCENARIO.object.start
GOAL = SCENARIO.goal
TIME_BUDGET_S = 60.0
STARTUP_TIMEOUT_S = 30.0
CALL_TIMEOUT_S = TIME_BUDGET_S + 15.0
TOPIC_TIMEOUT_S = 10.0
SLOW_TOLERANCE = 0.04
"""A tighter goal region: s1 then takes 3 s (informed PokeRRT) to 12 s (PokeRRT) to plan with seed 0,
long enough to be busy."""


def pose(x: float, y: float, yaw: float = 0.0, frame: str = WORLD_FRAME,
         orientation: Quaternion | None = None) -> PoseStamped:
    """A request pose; `orientation` replaces the yaw quaternion (to break it on purpose)."""
    msg = planar_pose_to_pose_stamped(PlanarPose(x, y, yaw), Time(), HALF_HEIGHT, frame)
    if orientation is not None:
        msg.pose.orientation = orientation
    return msg


def plan_request(start: PoseStamped | None = None, goal: PoseStamped | None = None,
                 tolerance: float = 0.0) -> GetPlan.Request:
    """A plan_poke request; by default s1's own task with the node's goal tolerance."""
    return GetPlan.Request(start=pose(START.x, START.y, START.yaw) if start is None else start,
                           goal=pose(*GOAL.position) if goal is None else goal,
                           tolerance=tolerance)


def stamped(messages: list[Any], stamp_ns: int) -> Any | None:
    """The message among `messages` whose header.stamp is `stamp_ns`, if any."""
    return next((m for m in messages if stamp_to_ns(m.header.stamp) == stamp_ns), None)


class PlannerHarness:
    """planner_node in its own process and the stack client, in one domain of their own."""

    def __init__(self, log_dir: Path, parameters: dict[str, Any]) -> None:
        self.parameters = parameters
        stack = Stack(log_dir)
        params_file = (stack.install_dir / 'poke_planner' / 'share' / 'poke_planner'
                       / 'config' / 'planner.yaml')
        stack.start(NodeSpec('poke_planner', PLANNER, [str(params_file)], parameters))
        self.stack_client = StackClient(stack)
        self.stack, self.node = stack, self.stack_client.node
        self.client = self.stack_client.plan_client
        self.statuses = self.stack_client.planner_statuses
        self.paths, self.sequences, self.graphs = (
            self.stack_client.paths, self.stack_client.sequences, self.stack_client.graphs)
        self.pose_publisher = self.stack_client.pose_pub
        self.spin_until = self.stack_client.spin_until

    def log(self) -> str:
        return self.stack.log_text(PLANNER)

    def call_all(self, requests: list[GetPlan.Request]
                 ) -> tuple[list[GetPlan.Response], list[Status]]:
        """Send all requests at once; their responses and the statuses they caused."""
        return self.stack_client.call_plans(requests, CALL_TIMEOUT_S)

    def call(self, request: GetPlan.Request) -> tuple[GetPlan.Response, Status]:
        """One request: its response and its status."""
        return self.stack_client.call_plan(request, CALL_TIMEOUT_S)

    def call_until(self, request: GetPlan.Request, accept: Callable[[Status], bool],
                   timeout: float) -> tuple[GetPlan.Response, Status]:
        """Repeat `request` until its status is accepted (the node sees a new pose stream)."""
        deadline = time.monotonic() + timeout
        response, status = self.call(request)
        while not accept(status) and time.monotonic() < deadline:
            response, status = self.call(request)
        return response, status

    def close(self) -> None:
        self.stack_client.close()
        self.stack.stop_all()


@contextmanager
def running_planner(log_dir: Path, **parameters: Any) -> Iterator[PlannerHarness]:
    harness = PlannerHarness(log_dir, {'scenario': 's1', **parameters})
    try:
        harness.stack_client.wait_ready(STARTUP_TIMEOUT_S)
        yield harness
    finally:
        harness.close()


@pytest.fixture(scope='module', params=['pokerrt', 'informed_pokerrt'])
def planner(request: pytest.FixtureRequest,
            tmp_path_factory: pytest.TempPathFactory) -> Iterator[PlannerHarness]:
    """planner_node with each planner in turn: both serve the same contract."""
    with running_planner(tmp_path_factory.mktemp('planner_node'),
                         time_budget_s=TIME_BUDGET_S, planner=request.param) as harness:
        yield harness


def assert_result(status: Status, result: PlanResult) -> None:
    assert status.message == result.value, status.values['reason']
    assert status.values['result'] == result.value


# --- valid requests -------------------------------------------------------------------------

def test_valid_request_plans_into_the_goal_region_and_publishes_the_plan(
        planner: PlannerHarness) -> None:
    response, status = planner.call(plan_request())

    assert_result(status, PlanResult.SUCCESS)
    poses = path_to_poses(response.plan)
    assert poses[0].distance_to(START) < 1e-6
    assert GOAL.contains(poses[-1])
    assert response.plan.header.frame_id == WORLD_FRAME
    assert all(p.pose.position.z == pytest.approx(HALF_HEIGHT) for p in response.plan.poses)
    assert tuple(status.values)[:len(PLANNER_STATUS_KEYS)] == PLANNER_STATUS_KEYS
    assert int_value(status, 'num_pokes') == len(poses) - 1
    assert int_value(status, 'simulated_pokes') >= len(poses) - 1
    assert status.values['planner'] == planner.parameters['planner']
    assert status.values['seed'] == '0'

    stamp = stamp_to_ns(response.plan.header.stamp)
    assert planner.spin_until(lambda: stamped(planner.paths, stamp) is not None
                              and stamped(planner.sequences, stamp) is not None,
                              TOPIC_TIMEOUT_S), 'path and poke sequence not published'
    assert path_to_poses(stamped(planner.paths, stamp)) == poses
    actions = poke_sequence_to_actions(stamped(planner.sequences, stamp))
    assert len(actions) == len(poses) - 1


def test_same_request_gives_the_same_plan(planner: PlannerHarness) -> None:
    first, _ = planner.call(plan_request())
    second, _ = planner.call(plan_request())
    assert path_to_poses(first.plan) == path_to_poses(second.plan)


def test_graph_markers_arrive(planner: PlannerHarness) -> None:
    response, status = planner.call(plan_request())
    assert_result(status, PlanResult.SUCCESS)
    stamp = stamp_to_ns(response.plan.header.stamp)
    assert planner.spin_until(lambda: any(stamp_to_ns(g.markers[0].header.stamp) == stamp
                                          for g in planner.graphs), TOPIC_TIMEOUT_S)
    markers = next(g.markers for g in planner.graphs
                   if stamp_to_ns(g.markers[0].header.stamp) == stamp)
    assert markers[0].action == Marker.DELETEALL
    named = {m.ns: m for m in markers[1:]}
    assert {ns: m.type for ns, m in named.items()} == {
        'edges': Marker.LINE_LIST, 'nodes': Marker.SPHERE_LIST,
        'path': Marker.LINE_STRIP, 'goal': Marker.CYLINDER}
    assert all(m.header.frame_id == WORLD_FRAME for m in markers)
    assert len(named['nodes'].points) == int_value(status, 'num_nodes')
    assert len(named['path'].points) == len(response.plan.poses)


def test_empty_start_frame_plans_from_the_latest_object_pose(planner: PlannerHarness) -> None:
    from_observation = plan_request(start=PoseStamped())
    _, status = planner.call(from_observation)
    assert_result(status, PlanResult.INVALID_START)
    assert status.values['reason'] == NO_POSE_REASON

    observed = pose(0.45, 0.0, 0.3)
    stream = planner.node.create_timer(1.0 / 30.0,
                                       lambda: planner.pose_publisher.publish(observed))
    try:
        response, status = planner.call_until(
            from_observation, lambda s: s.values['reason'] != NO_POSE_REASON, TOPIC_TIMEOUT_S)
        assert_result(status, PlanResult.SUCCESS)
        first = path_to_poses(response.plan)[0]
        assert (first.x, first.y, first.yaw) == pytest.approx((0.45, 0.0, 0.3), abs=1e-9)

        observed = pose(math.nan, 0.0)
        _, status = planner.call_until(
            from_observation, lambda s: s.message != PlanResult.SUCCESS.value, TOPIC_TIMEOUT_S)
        assert_result(status, PlanResult.INVALID_START)
        assert status.values['reason'] == (
            f'latest pose on {OBJECT_POSE_TOPIC}: position contains NaN or inf')
    finally:
        planner.node.destroy_timer(stream)


# --- bad requests ---------------------------------------------------------------------------

BAD_REQUESTS = {
    'NaN goal': (plan_request(goal=pose(math.nan, 0.1)), PlanResult.INVALID_REQUEST,
                 'goal position contains NaN or inf'),
    'inf start': (plan_request(start=pose(0.4, math.inf)), PlanResult.INVALID_REQUEST,
                  'start position contains NaN or inf'),
    'frame map': (plan_request(goal=pose(0.8, 0.1, frame='map')), PlanResult.INVALID_REQUEST,
                  "goal frame_id 'map' is not 'world'"),
    'unnormalised quaternion': (
        plan_request(start=pose(0.4, -0.05, orientation=Quaternion(w=2.0))),
        PlanResult.INVALID_REQUEST, 'start orientation quaternion is not normalised'),
    'non-planar orientation': (
        plan_request(goal=pose(0.8, 0.1, orientation=Quaternion(x=math.sin(0.2),
                                                                w=math.cos(0.2)))),
        PlanResult.INVALID_REQUEST, 'goal orientation is not planar'),
    'NaN tolerance': (plan_request(tolerance=math.nan), PlanResult.INVALID_REQUEST,
                      'tolerance nan is not a finite number'),
    'goal off the table': (plan_request(goal=pose(2.0, 0.0)), PlanResult.INVALID_GOAL,
                           'goal (2.000, 0.000) is off the table'),
    'start off the table': (plan_request(start=pose(0.4, 0.8)), PlanResult.INVALID_START,
                            'is not fully on the table'),
}


@pytest.mark.parametrize('case', BAD_REQUESTS)
def test_bad_request_is_refused_with_a_clear_reason(planner: PlannerHarness, case: str) -> None:
    request, result, reason = BAD_REQUESTS[case]
    response, status = planner.call(request)
    assert_result(status, result)
    assert reason in status.values['reason']
    assert response.plan.poses == []
    assert tuple(status.values)[:len(PLANNER_STATUS_KEYS)] == PLANNER_STATUS_KEYS
    assert int_value(status, 'num_pokes') == 0


def test_node_still_answers_after_bad_requests(planner: PlannerHarness) -> None:
    for request, _, _ in BAD_REQUESTS.values():
        planner.call(request)
    response, status = planner.call(plan_request())
    assert_result(status, PlanResult.SUCCESS)
    assert GOAL.contains(path_to_poses(response.plan)[-1])


def test_request_while_busy_is_refused_at_once(planner: PlannerHarness) -> None:
    slow = plan_request(tolerance=SLOW_TOLERANCE)
    responses, statuses = planner.call_all([slow, slow])

    # The refusal is published while the other request is still planning.
    assert_result(statuses[0], PlanResult.INVALID_REQUEST)
    assert statuses[0].values['reason'] == BUSY_REASON
    assert_result(statuses[1], PlanResult.SUCCESS)
    assert sorted(len(r.plan.poses) > 0 for r in responses) == [False, True]
    planned = next(r for r in responses if r.plan.poses)
    assert GoalRegion(GOAL.position, SLOW_TOLERANCE).contains(path_to_poses(planned.plan)[-1])


# --- timeouts, shutdown, start-up -----------------------------------------------------------

def test_timeout_reports_its_graph_and_shutdown_stops_a_search(tmp_path: Path) -> None:
    # A goal at the far end of robot 1's range: the search runs until its budget is spent.
    far = plan_request(goal=pose(1.1, 0.2), tolerance=0.03)
    # An integer for a number parameter is accepted (3 means 3.0 s).
    with running_planner(tmp_path, time_budget_s=3) as harness:
        _, status = harness.call(far)
        assert_result(status, PlanResult.TIMEOUT)
        assert harness.spin_until(lambda: bool(harness.graphs), TOPIC_TIMEOUT_S)
        namespaces = {m.ns for m in harness.graphs[-1].markers[1:]}
        # Edges too, unless a loaded machine let the search add nothing in its 3 s.
        assert {'nodes', 'goal'} <= namespaces <= {'edges', 'nodes', 'goal'}, \
            'no path marker without a plan'

        harness.client.call_async(far)
        assert harness.spin_until(lambda: harness.log().count('planning from') == 2,
                                  TOPIC_TIMEOUT_S), 'second search did not start'
        stopped = time.monotonic()
        exit_code = harness.stack.stop('planner_node')
        assert time.monotonic() - stopped < 2.0, 'shutdown waited for the search'
        assert exit_code == 0
        assert 'Traceback' not in harness.log() and 'exception' not in harness.log()


BAD_PARAMETERS = {
    'unknown_planner': ({'planner': 'rrt'}, "parameter 'planner': unknown planner 'rrt'"),
    # The baseline plans a pick-and-place, which no message of the nodes carries.
    'not_a_poke_planner': ({'planner': 'pick_and_place'},
                           "parameter 'planner': 'pick_and_place' does not plan pokes"),
    'push_planner': ({'planner': 'push'}, "parameter 'planner': 'push' does not plan pokes"),
    'missing_scenario': ({'scenario': 's9'}, 's9.yaml: no such scenario file'),
    'out_of_range': ({'goal_bias': 2.0}, 'goal_bias must be in [0, 1], got 2.0'),
    'wrong_type': ({'max_nodes': 'many'}, "parameter 'max_nodes' must be an integer, got 'many'"),
}


def test_bad_parameters_stop_the_node_with_a_clear_error(tmp_path: Path) -> None:
    with Stack(tmp_path) as stack:
        processes = {name: stack.start(NodeSpec('poke_planner', 'planner_node', [str(PARAMS_FILE)],
                                                parameters), name)
                     for name, (parameters, _) in BAD_PARAMETERS.items()}
        for name, (_, message) in BAD_PARAMETERS.items():
            assert processes[name].wait(timeout=STARTUP_TIMEOUT_S) == 1, stack.log_text(name)
            log = stack.log_text(name)
            assert 'cannot start: ' in log and message in log, log
            assert 'Traceback' not in log, log


def test_run_time_parameters_apply_from_the_next_request_and_bad_values_are_refused(
        planner: PlannerHarness) -> None:
    # The test process is a client of its own, as `ros2 param set` would be.
    parameters = AsyncParameterClient(planner.node, PLANNER)
    assert planner.spin_until(parameters.services_are_ready, TOPIC_TIMEOUT_S)

    def set_parameters(**values: Any) -> list[SetParametersResult]:
        future = parameters.set_parameters([Parameter(n, value=v) for n, v in values.items()])
        assert planner.spin_until(future.done, TOPIC_TIMEOUT_S), 'no answer to set_parameters'
        return future.result().results

    nominal = SCENARIO.object
    _, status = planner.call(plan_request())
    assert float_value(status, 'object_friction') == pytest.approx(nominal.friction)
    assert float_value(status, 'object_mass') == pytest.approx(nominal.mass)
    assert int_value(status, 'seed') == 0
    try:
        (negative,), (too_short,), (read_only,) = (
            set_parameters(object_friction=-0.2), set_parameters(time_budget_s=0.0),
            set_parameters(rollout_workers=1))
        assert not negative.successful and '-0.2' in negative.reason
        assert not too_short.successful and 'time_budget_s' in too_short.reason
        assert not read_only.successful and 'read-only' in read_only.reason
        assert all(r.successful for r in set_parameters(object_friction=0.75 * nominal.friction,
                                                        object_mass=1.2 * nominal.mass, seed=3))
        _, status = planner.call(plan_request())
        assert_result(status, PlanResult.SUCCESS)
        assert float_value(status, 'object_friction') == pytest.approx(0.75 * nominal.friction)
        assert float_value(status, 'object_mass') == pytest.approx(1.2 * nominal.mass)
        assert int_value(status, 'seed') == 3
        assert 'planning for an object of friction' in planner.log()
        # An integer for a number parameter is taken as that number, as at start-up; a budget
        # far too short for s1 times the next request out.
        (whole_seconds,) = set_parameters(time_budget_s=1)
        assert whole_seconds.successful, whole_seconds.reason
        assert all(r.successful for r in set_parameters(time_budget_s=0.01))
        _, status = planner.call(plan_request())
        assert_result(status, PlanResult.TIMEOUT)
        assert float_value(status, 'planning_time_s') < 1.0
    finally:  # the other tests of this module plan with the start-up parameters
        assert all(r.successful for r in set_parameters(
            object_friction=nominal.friction, object_mass=nominal.mass, seed=0,
            time_budget_s=TIME_BUDGET_S))


NODE_DEPLOYMENT = {'rollout_workers': 2, 'robust_samples': 8, 'robust_goal_margin': 0.01}
"""Where planner.yaml departs from the library's defaults on purpose: the node owns the
machine's cores, a library caller (tests, the multi-process benchmark) may not; and the node
faces a real object (robust_samples, robust_goal_margin), the benchmark's replay a nominal one."""


def test_planner_yaml_sets_every_parameter_to_its_default() -> None:
    parameters = yaml.safe_load(PARAMS_FILE.read_text())['planner_node']['ros__parameters']
    defaults = parameter_defaults() | NODE_DEPLOYMENT
    assert parameters == defaults
    assert {name: type(v) for name, v in parameters.items()} == {
        name: type(v) for name, v in defaults.items()}
