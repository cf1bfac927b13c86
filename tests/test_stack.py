"""The whole stack as a user runs it: goals in, the object at the goal, statuses and bags out.

sim_bridge_node, planner_node and executor_node run as installed executables with the
config/ parameter files (see conftest.py: the `stack` and `start_stack` fixtures are
`StackClient`s, the client of `make demo` and `make bench-stack`). Most tests share one s1 stack and start from
the scenario start (`reset_sim`); s5 and the disturbed run have stacks of their own.
"""
from __future__ import annotations

import math
import subprocess
import time
from dataclasses import fields
from pathlib import Path

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion
from mcap.reader import make_reader
from rcl_interfaces.msg import Log
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader

from poke_interfaces_py.conversions import (
    diagnostic_to_status, float_value, int_value, path_to_poses, poke_sequence_to_actions,
    pose_stamped_to_planar_pose, stamp_to_ns,
)
from poke_interfaces_py.domain import (
    ExecutorState, FailureCause, Level, PlanarPose, Status, StrikeState,
)
from poke_interfaces_py.names import (
    CLOCK_TOPIC, DIAGNOSTICS_TOPIC, EXECUTOR_STATUS_KEYS, EXECUTOR_STATUS_TOPIC, GOAL_TOPIC,
    OBJECT_POSE_TOPIC, PLANNER_IDLE, PLANNER_PATH_TOPIC, PLANNER_POKE_SEQUENCE_TOPIC,
    ROSOUT_TOPIC,
)
from poke_interfaces_py.reasons import GOAL_CANCELED as CANCELED_REASON
from poke_interfaces_py.reasons import GOAL_PREEMPTED as PREEMPTED_REASON
from poke_planner.execution.object_estimate import EstimatorSettings
from poke_planner.nodes.executor_node import ExecutorParameters
from poke_planner.recording.bag_writer import TYPESTORE
from poke_planner.tools.launcher import (
    EXECUTOR, PLANNER, NodeSpec, Stack, executable_path, find_install_dir, wait_for,
)

pytestmark = pytest.mark.stack

SRC = Path(__file__).resolve().parents[1] / 'src'
EXECUTOR_CONFIG = SRC / 'poke_planner/config/executor.yaml'

RUN_TIMEOUT_S = 90.0
"""One s1 goal: a plan within the 60 s test budget, then a few pokes at full speed."""
PLANNING_TIMEOUT_S = 30.0
DRIVER_TIMEOUT_S = 3.0
"""The executor's driver_timeout_s in the test stacks (conftest.node_specs)."""
TOPIC_TIMEOUT_S = 5.0


def in_goal_region(harness, pose: PlanarPose, tolerance: float) -> bool:
    gx, gy = harness.scenario.goal.position
    return math.hypot(pose.x - gx, pose.y - gy) <= tolerance


def assert_succeeded(harness, status: Status, tolerance: float) -> None:
    """SUCCEEDED, and the tracked object pose, a moment later, is in the goal region."""
    assert status.message == ExecutorState.SUCCEEDED.value, \
        f"{status.message}: {status.values['reason']}\n{harness.logs()}"
    assert int_value(status, 'pokes_executed') >= 1
    harness.let_subscribers_catch_up()
    assert in_goal_region(harness, harness.pose, tolerance), harness.pose


def run_scenario_goal(harness, timeout: float = RUN_TIMEOUT_S) -> Status:
    """From the scenario start, the scenario's goal; its terminal status."""
    harness.reset_sim()
    harness.publish_scenario_goal()
    return harness.wait_for_terminal_status(timeout)


# --- stacks of their own ------------------------------------------------------------------
# Before the shared stack's tests: pytest starts the module's `stack` at its first test and
# stops it after the last, and an idle stack's topics cost a core's third per node.

def test_the_object_reaches_the_goal_through_the_tunnel_in_s5(start_stack):
    """Planner seed 0: its first plan takes seconds on two cores (measured 2.6 s; seeds 3 and
    6 time out at 30 s), and the replans the tunnel poke causes are bounded by the budget."""
    harness = start_stack(scenario='s5', planner={'time_budget_s': 120.0, 'seed': 0})
    status = run_scenario_goal(harness, timeout=240.0)
    assert_succeeded(harness, status, harness.scenario.goal.tolerance)


def test_a_disturbed_run_replans_and_still_succeeds(start_stack):
    """Friction and mass the planner does not know (seed 4: friction 0.265 instead of 0.3,
    mass 0.113 kg instead of 0.087 kg) push the object off its plan. Tracking noise is off,
    so the run, and its replan, is the same every time."""
    harness = start_stack(sim={
        'disturbance.enabled': True, 'disturbance.seed': 4, 'disturbance.friction_sigma': 0.3,
        'disturbance.mass_sigma': 0.3, 'disturbance.pose_noise_m': 0.0,
        'disturbance.pose_noise_rad': 0.0})
    status = run_scenario_goal(harness)
    assert_succeeded(harness, status, harness.scenario.goal.tolerance)
    assert int_value(status, 'replans') >= 1
    assert harness.wait_for_state(ExecutorState.REPLANNING, 0.0)


def test_the_executor_learns_a_slipperier_object_within_two_pokes(start_stack):
    """The sim bridge's object slides on 25 % less friction than the scenario says (no tracker
    noise): the executor's estimate, in its status from the goal's start, gets close to the
    real friction in two pokes, the goal is reached, and every DONE strike status reports the
    friction it was simulated with."""
    harness = start_stack(sim={'disturbance.friction_scale': 0.75})
    status = run_scenario_goal(harness)
    assert_succeeded(harness, status, harness.scenario.goal.tolerance)
    nominal = harness.scenario.object.friction
    real = 0.75 * nominal
    estimates = {int_value(s, 'pokes_executed'): float_value(s, 'friction_estimate')
                 for s in harness.statuses[harness.goal_mark:]}
    assert estimates[0] == pytest.approx(nominal, rel=0.01)
    assert abs(estimates[1] - real) < abs(nominal - real), estimates
    assert abs(estimates[2] / real - 1.0) <= 0.1, estimates
    assert float_value(status, 'friction_estimate_std') < 0.1 * nominal
    # The simulated arm says what friction its strikes met: the truth a benchmark judges by.
    met = [float_value(s, 'sim_friction') for s in harness.strike_statuses
           if s.message == StrikeState.DONE.value]
    assert met and all(f == pytest.approx(real) for f in met)


def test_an_object_beyond_reach_fails_at_once_saying_where_it_is(start_stack, tmp_path):
    scenario = yaml.safe_load((SRC / 'poke_interfaces_py/config/s1.yaml').read_text())
    scenario['object']['start'] = [1.25, 0.30, 0.0]
    path = tmp_path / 'beyond_reach.yaml'
    path.write_text(yaml.safe_dump(scenario))
    harness = start_stack(scenario=str(path))
    harness.publish_scenario_goal()
    status = harness.wait_for_terminal_status(PLANNING_TIMEOUT_S)
    assert status.message == ExecutorState.FAILED.value
    reason = status.values['reason']
    assert "out of robot 1's reach" in reason and '(1.250, 0.300' in reason, reason
    assert status.values['failure'] == FailureCause.OUT_OF_REACH.value
    assert int_value(status, 'pokes_executed') == 0 and int_value(status, 'replans') == 0
    assert float_value(status, 'planning_time_s') < 5.0


# --- the s1 stack shared by the tests below -----------------------------------------------

def test_the_object_reaches_the_goal_in_s1(stack):
    status = run_scenario_goal(stack)
    assert_succeeded(stack, status, stack.scenario.goal.tolerance)
    assert list(status.values)[:len(EXECUTOR_STATUS_KEYS)] == list(EXECUTOR_STATUS_KEYS)
    assert float_value(status, 'task_time_s') == pytest.approx(
        float_value(status, 'planning_time_s') + float_value(status, 'execution_time_s'))
    assert float_value(status, 'goal_distance_m') <= stack.scenario.goal.tolerance
    states = [s.message for s in stack.statuses]
    assert states.index('PLANNING') < states.index('EXECUTING') < states.index('SUCCEEDED')
    # /diagnostics (what rqt_runtime_monitor shows) repeats the statuses' key values.
    assert stack.spin_until(lambda: any(
        h.message == 'succeeded' for h in stack.health_of(EXECUTOR)), TOPIC_TIMEOUT_S)
    executor = [h for h in stack.health_of(EXECUTOR) if h.message == 'succeeded'][-1]
    assert executor.level is Level.OK
    assert executor.values['pokes_executed'] == status.values['pokes_executed']
    planner = stack.health_of(PLANNER)[-1]
    assert (planner.message, planner.values['last_result']) == (PLANNER_IDLE, 'SUCCESS')


BAD_GOALS = [
    ({'x': math.nan, 'y': 0.1}, 'invalid goal: position contains NaN or inf'),
    ({'x': 0.8, 'y': math.inf}, 'invalid goal: position contains NaN or inf'),
    ({'x': 0.8, 'y': 0.1, 'frame': 'map'}, "invalid goal: frame_id 'map' is not 'world'"),
    ({'x': 0.8, 'y': 0.1, 'orientation': Quaternion(w=2.0)}, 'not normalised'),
    ({'x': 2.0, 'y': 0.0}, 'off the table'),
]


def test_bad_goals_fail_with_their_reasons_and_the_next_goal_succeeds(stack):
    """Five bad goals in a row, each FAILED with what is wrong with it; then a good one."""
    stack.reset_sim()
    for goal, expected in BAD_GOALS:
        stack.publish_goal(**goal)
        status = stack.wait_for_terminal_status(PLANNING_TIMEOUT_S)
        assert status.message == ExecutorState.FAILED.value, (goal, status.values['reason'])
        assert expected in status.values['reason'], goal
    assert_succeeded(stack, run_scenario_goal(stack), stack.scenario.goal.tolerance)


def test_a_new_goal_preempts_the_current_one(stack):
    stack.reset_sim()
    first = stack.publish_scenario_goal()
    first_xy = (first.pose.position.x, first.pose.position.y)
    stack.wait_for_state(ExecutorState.PLANNING, PLANNING_TIMEOUT_S)
    second_xy = (0.70, 0.0)
    stack.publish_goal(*second_xy)
    preempted = stack.wait_for_terminal_status(PLANNING_TIMEOUT_S, goal=first_xy)
    assert (preempted.message, preempted.values['reason']) == ('CANCELED', PREEMPTED_REASON)
    status = stack.wait_for_terminal_status(RUN_TIMEOUT_S)
    assert status.message == ExecutorState.SUCCEEDED.value, status.values['reason']
    assert stack.wait_for_state(ExecutorState.PLANNING, 0.0)  # the second goal ran
    stack.let_subscribers_catch_up()
    assert math.dist((stack.pose.x, stack.pose.y), second_xy) <= stack.scenario.goal.tolerance


def test_cancel_stops_a_run(stack):
    stack.reset_sim()
    stack.publish_scenario_goal()
    stack.wait_for_state(ExecutorState.PLANNING, PLANNING_TIMEOUT_S)
    assert stack.cancel().success
    status = stack.wait_for_terminal_status(PLANNING_TIMEOUT_S)
    assert (status.message, status.values['reason']) == ('CANCELED', CANCELED_REASON)
    response = stack.cancel()
    assert not response.success and 'no goal' in response.message


@pytest.fixture(scope='module')
def recorded_run(stack, tmp_path_factory) -> Path:
    """The bag of one s1 goal, recorded by recorder_node (the stack's config/ parameters plus
    the tests' overrides). The recorder counts as up once its health says the bag holds the
    parameters of every node of the stack."""
    bag_dir = tmp_path_factory.mktemp('recorded') / 'bag'
    stack.start_recorder(bag_dir)
    status = run_scenario_goal(stack)
    assert_succeeded(stack, status, stack.scenario.goal.tolerance)
    assert stack.stop_recorder() == 0
    return bag_dir


def test_a_recorded_run_holds_goal_poses_plan_pokes_and_statuses(stack, recorded_run):
    found: dict[str, list] = {}
    with AnyReader([recorded_run], default_typestore=TYPESTORE) as reader:
        for connection, _, raw in reader.messages():
            found.setdefault(connection.topic, []).append(
                TYPESTORE.deserialize_cdr(raw, connection.msgtype))
    goal = pose_stamped_to_planar_pose(found[GOAL_TOPIC][-1])
    assert (goal.x, goal.y) == stack.scenario.goal.position
    assert len(found[OBJECT_POSE_TOPIC]) > 10
    path, sequence = found[PLANNER_PATH_TOPIC][-1], found[PLANNER_POKE_SEQUENCE_TOPIC][-1]
    assert stamp_to_ns(path.header.stamp) == stamp_to_ns(sequence.header.stamp)
    assert len(path_to_poses(path)) == len(poke_sequence_to_actions(sequence)) + 1
    states = [diagnostic_to_status(m).message for m in found[EXECUTOR_STATUS_TOPIC]]
    assert {'PLANNING', 'EXECUTING'} <= set(states) and states[-1] == 'SUCCEEDED'


def test_an_mcap_reader_finds_the_logs_the_health_and_what_the_run_was(stack, recorded_run):
    """The bag read with the `mcap` package alone: ROS 2 Jazzy's own topics are in it, and the
    metadata says which scenario, parameters and version the run had."""
    with (recorded_run / f'{recorded_run.name}.mcap').open('rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        topics = {channel.topic for channel in summary.channels.values()}
        counts = {summary.channels[channel_id].topic: count for channel_id, count
                  in summary.statistics.channel_message_counts.items()}
        logs = [deserialize_message(message.data, Log) for _, _, message
                in reader.iter_messages(topics=[ROSOUT_TOPIC])]
        health = [status for _, _, message in reader.iter_messages(topics=[DIAGNOSTICS_TOPIC])
                  for status in deserialize_message(message.data, DiagnosticArray).status]
        (record,) = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
    assert {ROSOUT_TOPIC, DIAGNOSTICS_TOPIC, CLOCK_TOPIC, GOAL_TOPIC, OBJECT_POSE_TOPIC,
            EXECUTOR_STATUS_TOPIC} <= topics
    assert counts[ROSOUT_TOPIC] == len(logs) > 0
    assert any(log.name == 'executor_node' and log.msg.startswith('SUCCEEDED: ')
               for log in logs), [log.msg for log in logs]
    assert {'sim_bridge_node', 'planner_node', 'executor_node', 'recorder_node'} <= \
        {status.name for status in health}
    recorder = [{kv.key: kv.value for kv in status.values} for status in health
                if status.name == 'recorder_node' and status.message == 'recording']
    assert recorder and int(recorder[-1]['messages']) > 0  # messages written, every beat

    custom = yaml.safe_load(record.metadata['serialized_metadata'])['custom_data']
    assert custom['pokerrt.scenario'] == Path(stack.scenario.source).read_text()
    assert f"<version>{custom['pokerrt.version']}</version>" in \
        (SRC / 'poke_planner/package.xml').read_text()
    parameters = {node: yaml.safe_load(custom[f'pokerrt.parameters/{node}'])[f'/{node}']
                  ['ros__parameters'] for node in ('sim_bridge_node', 'planner_node',
                                                   'executor_node')}
    # The values the nodes ran with: the config/ files plus the tests' overrides.
    assert parameters['sim_bridge_node']['scenario'] == 's1'
    assert parameters['sim_bridge_node']['real_time_factor'] == 0.0
    assert parameters['planner_node']['time_budget_s'] == 60.0
    assert parameters['executor_node']['driver_timeout_s'] == DRIVER_TIMEOUT_S
    with EXECUTOR_CONFIG.open() as config:
        configured = yaml.safe_load(config)['executor_node']['ros__parameters']
    assert parameters['executor_node']['max_replans'] == configured['max_replans']


def test_run_report_reports_on_the_bag_alone(recorded_run):
    """README: `install/poke_planner/lib/poke_planner/run_report BAG`, nothing else."""
    run_report = executable_path(find_install_dir(), 'poke_planner', 'run_report')
    done = subprocess.run([str(run_report), str(recorded_run)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'scenario: s1 (stored in the bag, recorded from ' in done.stdout
    assert 'outcome: SUCCEEDED' in done.stdout
    assert '  poke 1: ' in done.stdout  # the per-poke errors and times
    picture = recorded_run.with_name(recorded_run.name + '.png')
    assert picture.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_killing_the_sim_bridge_mid_run_fails_the_goal(stack):
    stack.reset_sim()
    stack.publish_scenario_goal()
    stack.wait_for_state(ExecutorState.PLANNING, PLANNING_TIMEOUT_S)
    killed = time.monotonic()
    stack.stack.kill('sim_bridge_node')
    try:
        status = stack.wait_for_terminal_status(DRIVER_TIMEOUT_S + 5.0)
        assert status.message == ExecutorState.FAILED.value
        assert 'sim bridge' in status.values['reason']
        assert time.monotonic() - killed < DRIVER_TIMEOUT_S + 3.0
    finally:
        stack.restart('sim_bridge_node')
    assert_succeeded(stack, run_scenario_goal(stack), stack.scenario.goal.tolerance)


# --- configuration ------------------------------------------------------------------------

def test_the_config_file_documents_the_node_defaults():
    config = yaml.safe_load(EXECUTOR_CONFIG.read_text())
    documented = config['executor_node']['ros__parameters']
    assert documented == {**{f.name: f.default for f in fields(ExecutorParameters)},
                          'estimation': {f.name: f.default for f in fields(EstimatorSettings)}}


def test_an_invalid_parameter_stops_the_node_with_its_name(tmp_path):
    with Stack(tmp_path) as stack:
        process = stack.start(NodeSpec('poke_planner', 'executor_node',
                                       [str(EXECUTOR_CONFIG)],
                                       {'replan_position_m': -1.0}))
        assert wait_for(lambda: process.poll() is not None, timeout=30.0)
        assert process.returncode == 1
        assert 'replan_position_m' in stack.log_text('executor_node')
