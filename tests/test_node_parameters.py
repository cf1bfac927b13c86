"""Every node declares its parameters the same way, tested in-process (no ROS processes).

Each node class takes `context` and `parameter_overrides`, as rclpy's own tests build nodes:
a test gives it a private Context and the values a user would pass with `-p`.
"""
from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.context import Context
from rclpy.parameter import Parameter

from poke_interfaces_py.domains import release_domain_id, reserve_domain_id
from poke_interfaces_py.parameters import current_settings
from poke_interfaces_py.settings import SettingError
from poke_planner.nodes.executor_node import ExecutorNode, ExecutorParameters
from poke_planner.nodes.planner_node import PlannerNode
from poke_planner.nodes.recorder_node import RecorderNode
from poke_sim_bridge.sim_bridge_node import SimBridgeNode

pytestmark = pytest.mark.unit


@pytest.fixture
def context() -> Iterator[Context]:
    context = Context()
    domain = reserve_domain_id()
    rclpy.init(context=context, domain_id=domain)
    yield context
    rclpy.try_shutdown(context=context)
    release_domain_id(domain)


def build(node_class: type, context: Context, **values: object):
    return node_class(context=context,
                      parameter_overrides=[Parameter(n, value=v) for n, v in values.items()])


@pytest.mark.parametrize('node_class, name, value, message', [
    (PlannerNode, 'goal_bias', 2.0, 'goal_bias must be in [0, 1], got 2.0'),
    (PlannerNode, 'seed', -1, 'seed must be in [0, 2147483647], got -1'),
    (PlannerNode, 'max_nodes', 'many', "parameter 'max_nodes' must be an integer, got 'many'"),
    (ExecutorNode, 'replan_position_m', -1.0, 'replan_position_m must be in [0.001, 1]'),
    (ExecutorNode, 'max_replans', 2.5, "parameter 'max_replans' must be an integer, got 2.5"),
    (SimBridgeNode, 'pose_rate_hz', 5.0, 'pose_rate_hz must be in [30, 1000], got 5.0'),
    (SimBridgeNode, 'disturbance.seed', -3, 'disturbance.seed must be in [0, 2147483647]'),
    (PlannerNode, 'scenario', 's9', "parameter 'scenario': "),
    (SimBridgeNode, 'scenario', 's9', "parameter 'scenario': "),
    (RecorderNode, 'topics', ['/nope'], "parameter 'topics' must list topics of the stack"),
    (RecorderNode, 'scenario_node', 'sim_node', "parameter 'scenario_node' must be one of"),
], ids=['planner-range', 'planner-seed', 'planner-type', 'executor-range', 'executor-type',
        'sim-range', 'sim-nested', 'planner-scenario', 'sim-scenario', 'recorder-topics',
        'recorder-scenario-node'])
def test_a_bad_value_is_refused_at_construction_naming_the_parameter(
        context, tmp_path, node_class, name, value, message):
    extra = {'output': str(tmp_path / 'bag')} if node_class is RecorderNode else {}
    with pytest.raises(SettingError) as refused:
        build(node_class, context, **extra, **{name: value})
    assert message in str(refused.value)


def test_a_number_parameter_takes_an_integer_and_keeps_its_type_and_range(context):
    node = build(ExecutorNode, context, goal_timeout_s=120, max_replans=3)
    try:
        assert node.parameters.goal_timeout_s == 120.0
        assert node.get_parameter('goal_timeout_s').type_ is Parameter.Type.DOUBLE
        descriptor = node.describe_parameter('goal_timeout_s')
        assert descriptor.type == ParameterType.PARAMETER_DOUBLE and not descriptor.read_only
        assert node.describe_parameter('model_step').read_only
        assert (descriptor.floating_point_range[0].from_value,
                descriptor.floating_point_range[0].to_value) == (1.0, 86400.0)
        assert node.describe_parameter('max_replans').integer_range[0].to_value == 1000
    finally:
        node.destroy_node()


def test_the_planner_parameter_offers_the_registrys_planners(context):
    node = build(PlannerNode, context, planner='pokerrt')
    try:
        assert node.planner.name == 'pokerrt'
        description = node.describe_parameter('planner').description
        assert all(name in description
                   for name in ('pokerrt', 'pokerrt_star', 'informed_pokerrt'))
    finally:
        node.destroy_node()
    with pytest.raises(SettingError, match="unknown planner 'rrt'; choose one of "
                                           'informed_pokerrt, low_impulse_pokerrt, '
                                           'low_impulse_pokerrt_star, ompl_est, ompl_kpiece1, '
                                           'ompl_rrt, pokerrt, pokerrt_star'):
        build(PlannerNode, context, planner='rrt')


def test_a_recorder_refuses_an_output_that_exists_as_a_parameter_error(context, tmp_path):
    with pytest.raises(SettingError, match="parameter 'output': .* exists already"):
        build(RecorderNode, context, output=str(tmp_path))


def test_the_executors_thresholds_and_timeouts_change_at_run_time_the_rest_stay_fixed(context):
    node = build(ExecutorNode, context)
    try:
        whole, too_far, fixed = (node.set_parameters([Parameter(name, value=value)])[0]
                                 for name, value in (('goal_timeout_s', 30),
                                                     ('replan_position_m', 5.0),
                                                     ('planner_node', 'other_planner')))
        assert whole.successful, whole.reason
        assert node.get_parameter('goal_timeout_s').value == 30.0
        assert current_settings(node, ExecutorParameters).goal_timeout_s == 30.0
        assert not too_far.successful and 'replan_position_m' in too_far.reason
        assert not fixed.successful and 'read-only' in fixed.reason
        assert 'settable at run time' in node.describe_parameter('goal_timeout_s').description
        assert 'read-only' in node.describe_parameter('planner_node').description
    finally:
        node.destroy_node()
