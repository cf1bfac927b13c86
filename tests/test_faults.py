"""Faults and load, as a user meets them over ROS: a planner that dies or is restarted,
planning abandoned by preemption and cancel, and a request whose handling raises.

The stack is s1's (conftest.node_specs). A slow plan is a goal at the far end of robot 1's
range: its search runs until the planner's budget (60 s in the test stacks) is spent.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.srv import GetPlan
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from poke_interfaces_py.conversions import (
    bool_value, diagnostic_to_status, int_value, ns_to_stamp, planar_pose_to_pose_stamped,
)
from poke_interfaces_py.domain import ExecutorState, FailureCause, PlanarPose, PlanResult
from poke_interfaces_py.domains import release_domain_id, reserve_domain_id
from poke_interfaces_py.names import (
    PLAN_POKE_SERVICE, PLANNER_IDLE, PLANNER_PLANNING, PLANNER_STATUS_TOPIC,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.reasons import PLANNING_CANCELED
from poke_planner.nodes.planner_node import PlannerNode
from poke_planner.tools.launcher import PLANNER
from test_stack import PLANNING_TIMEOUT_S, RUN_TIMEOUT_S, assert_succeeded, run_scenario_goal

pytestmark = pytest.mark.stack

FAR_GOAL = (1.1, 0.2)
"""Within the table but beyond what informed PokeRRT reaches from s1's start: planning runs on."""
PLANNER_SILENCE_S = 6.0  # the executor's planner_silence_s (config/executor.yaml)


def planner_is_planning(stack, since: float) -> bool:
    """The planner's health on /diagnostics said 'planning' after `since`."""
    return any(s.message == PLANNER_PLANNING for s in stack.health_of(PLANNER, since))


def start_slow_goal(stack) -> float:
    """Send FAR_GOAL and wait until the planner works on it; when it started to."""
    stack.reset_sim()
    sent = time.monotonic()
    stack.publish_goal(*FAR_GOAL)
    assert stack.spin_until(lambda: planner_is_planning(stack, sent), PLANNING_TIMEOUT_S), \
        stack.logs()
    return sent


def test_a_killed_planner_fails_the_goal_naming_it_and_a_restarted_one_serves_the_next(stack):
    start_slow_goal(stack)
    killed = time.monotonic()
    stack.stack.kill(PLANNER)
    try:
        status = stack.wait_for_terminal_status(PLANNER_SILENCE_S + 5.0, goal=FAR_GOAL)
        noticed = time.monotonic() - killed
        assert status.message == ExecutorState.FAILED.value
        assert status.values['failure'] == FailureCause.PLANNER.value
        assert 'planner_node' in status.values['reason'], status.values['reason']
        assert noticed < PLANNER_SILENCE_S + 2.0, noticed
    finally:
        stack.restart(PLANNER)
    assert_succeeded(stack, run_scenario_goal(stack), stack.scenario.goal.tolerance)


def test_a_preempting_goals_planning_starts_within_a_second(stack):
    start_slow_goal(stack)
    first_requests = {s.values.get('request_id') for s in stack.health_of(PLANNER)}
    preempted = time.monotonic()
    stack.publish_scenario_goal()

    def planning_the_new_goal() -> bool:
        return any(s.message == PLANNER_PLANNING and s.values.get('request_id') not in first_requests
                   for s in stack.health_of(PLANNER, preempted))
    assert stack.spin_until(planning_the_new_goal, PLANNING_TIMEOUT_S), stack.logs()
    assert time.monotonic() - preempted < 1.0, stack.logs()
    # The planner answered the abandoned request, saying why. (The executor's CANCELED of
    # the first goal is on a latched depth-1 topic, 10 ms before the next goal's PLANNING: a
    # loaded client may never see it, so the planner's status stream is the witness.)
    assert stack.spin_until(lambda: any(
        s.values['reason'] == PLANNING_CANCELED and bool_value(s, 'canceled')
        for s in stack.planner_statuses), PLANNING_TIMEOUT_S)
    assert_succeeded(stack, stack.wait_for_terminal_status(RUN_TIMEOUT_S),
                     stack.scenario.goal.tolerance)


def test_cancel_during_planning_frees_the_planner(stack):
    start_slow_goal(stack)
    assert stack.cancel().success
    assert stack.wait_for_terminal_status(PLANNING_TIMEOUT_S).message == \
        ExecutorState.CANCELED.value
    canceled = time.monotonic()
    assert stack.spin_until(lambda: stack.health_of(PLANNER, canceled)
                            and stack.health_of(PLANNER, canceled)[-1].message == PLANNER_IDLE, 2.0)
    height = stack.scenario.object.half_height
    start = planar_pose_to_pose_stamped(stack.scenario.object.start, ns_to_stamp(1), height)
    goal = planar_pose_to_pose_stamped(PlanarPose(*stack.scenario.goal.position, 0.0),
                                       ns_to_stamp(1), height)
    _, status = stack.call_plan(GetPlan.Request(start=start, goal=goal), RUN_TIMEOUT_S)
    assert status.message == PlanResult.SUCCESS.value, status.values['reason']


# --- a request whose handling raises (planner_node in this process) -------------------------

@pytest.fixture
def raising_planner() -> Iterator[tuple[PlannerNode, Node]]:
    """planner_node in this process, its planner broken, and a client node, spinning."""
    domain = reserve_domain_id()
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = PlannerNode(context=context, parameter_overrides=[
        Parameter('scenario', value='s1'), Parameter('planner', value='pokerrt')])

    def broken(*args: object, **kwargs: object) -> None:
        raise ValueError('expected non-negative integer')
    node.planner.solve = broken
    client = rclpy.create_node('fault_client', context=context)
    executor = MultiThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        yield node, client
    finally:
        executor.shutdown()
        node.destroy_node()
        client.destroy_node()
        rclpy.try_shutdown(context=context)
        spinner.join(timeout=10.0)
        release_domain_id(domain)


def test_a_request_whose_handling_raises_is_answered_with_an_error_status(raising_planner):
    _, client = raising_planner
    statuses, reported, answered = [], threading.Event(), threading.Event()

    def on_status(msg: DiagnosticStatus) -> None:
        statuses.append(diagnostic_to_status(msg))
        reported.set()
    client.create_subscription(DiagnosticStatus, PLANNER_STATUS_TOPIC, on_status,
                               qos_for(PLANNER_STATUS_TOPIC))
    plan = client.create_client(GetPlan, PLAN_POKE_SERVICE)
    assert plan.wait_for_service(timeout_sec=10.0)
    start = planar_pose_to_pose_stamped(PlanarPose(0.4, -0.05, 0.0), ns_to_stamp(42 * 10**9),
                                        0.025)
    goal = planar_pose_to_pose_stamped(PlanarPose(0.8, 0.1, 0.0), ns_to_stamp(0), 0.025)
    future = plan.call_async(GetPlan.Request(start=start, goal=goal))
    future.add_done_callback(lambda _: answered.set())
    assert answered.wait(10.0), 'the request was never answered'
    assert reported.wait(10.0), 'no status for the request'
    assert future.result().plan.poses == []
    status = statuses[-1]
    assert status.message == PlanResult.NO_PLAN.value
    assert bool_value(status, 'internal_error')
    assert 'expected non-negative integer' in status.values['reason']
    assert int_value(status, 'request_id') == 42 * 10**9
