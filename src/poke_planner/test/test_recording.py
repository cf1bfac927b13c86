"""Recording runs: BagWriter, the bag's metadata, the installed recorder_node under
SIGTERM/SIGINT, run_report."""
import dataclasses
import math
import os
import signal
import struct
import subprocess
import time
from dataclasses import astuple
from datetime import datetime, timezone
from pathlib import Path

import pytest
import rclpy
import yaml
from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.serialization import serialize_message
from rclpy.signals import SignalHandlerOptions
from rosbags.highlevel import AnyReader
from visualization_msgs.msg import MarkerArray

from poke_interfaces_py import names
from poke_interfaces_py.conversions import (
    executor_status, ns_to_stamp, plan_to_path, plan_to_poke_sequence,
    planar_pose_to_pose_stamped, poke_sequence_to_actions, status_to_diagnostic,
)
from poke_interfaces_py.domain import ExecutorState, PlanarPose, PokeAction, PokePlan
from poke_interfaces_py.domains import release_domain_id, reserve_domain_id
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario, resolve_scenario_path
from poke_planner.recording import run_report
from poke_planner.recording.bag_writer import TYPESTORE, BagWriter, BagWriterError
from poke_planner.recording.run_metadata import (
    GIT_KEY, SCENARIO_KEY, STARTED_KEY, VERSION_KEY, RunMetadata, parameters_key,
    parameters_metadata, recording_metadata, scenario_metadata,
)
from poke_planner.nodes.graph_markers import graph_markers
from poke_planner.planning.problem import GraphSnapshot
from poke_planner.recording.topics import TOPIC_TYPES, message_type_name
from poke_planner.tools.launcher import NodeSpec, Stack, wait_for

STAMP = Time(sec=1_700_000_000, nanosec=5)
HALF_HEIGHT = 0.025
GOAL = PlanarPose(0.85, 0.10, 0.3)
POKE = PokeAction(contact_point=(0.455, 0.0), normal=(-1.0, 0.0), striking_point=(0.405, 0.0),
                  speed=0.6, height=HALF_HEIGHT)
PLAN = PokePlan(actions=(POKE, POKE), poses=(PlanarPose(0.5, 0.0, 0.0),
                                             PlanarPose(0.65, 0.03, 0.1),
                                             PlanarPose(0.84, 0.09, 0.25)))
SETTLE_S = 20.0  # bound on discovery and delivery waits


def pose_msg(pose: PlanarPose):
    return planar_pose_to_pose_stamped(pose, STAMP, HALF_HEIGHT)


def status_msg(state: ExecutorState, pokes: int = 0, replans: int = 0, planning: float = 0.0,
               execution: float = 0.0, error: float = math.nan, yaw_error: float = math.nan):
    return status_to_diagnostic(executor_status(
        state, f'{state.value.lower()} for the test', pokes, replans, planning, execution,
        error, yaw_error))


def custom_data(bag_dir: Path) -> dict[str, str]:
    """The custom_data of the bag's metadata.yaml, as rosbag2 tools read it."""
    metadata = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())
    return metadata['rosbag2_bagfile_information']['custom_data'] or {}


def read_bag(bag_dir: Path) -> dict[str, list[tuple[int, object]]]:
    """Every message of the bag, decoded with the Jazzy typestore, per topic."""
    found: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
        for connection, timestamp, raw in reader.messages():
            found.setdefault(connection.topic, []).append(
                (timestamp, TYPESTORE.deserialize_cdr(raw, connection.msgtype)))
    return found


def planar(msg) -> tuple[float, float, float]:
    return (msg.pose.position.x, msg.pose.position.y, msg.pose.orientation.z)


def xy_yaw(pose: PlanarPose) -> tuple[float, float, float]:
    return (pose.x, pose.y, pose.yaw)


def action_numbers(action: PokeAction) -> tuple[float, ...]:
    contact, normal, striking, speed, height = astuple(action)
    return (*contact, *normal, *striking, speed, height)


# --- BagWriter ----------------------------------------------------------------------------

@pytest.mark.unit
def test_bag_writer_round_trips_serialized_messages(tmp_path):
    bag_dir = tmp_path / 'bag'
    sequence = plan_to_poke_sequence(PLAN, STAMP)
    with BagWriter(bag_dir) as bag:
        for topic in (names.GOAL_TOPIC, names.PLANNER_POKE_SEQUENCE_TOPIC,
                      names.EXECUTOR_STATUS_TOPIC):
            bag.add_topic(topic, message_type_name(TOPIC_TYPES[topic]))
        assert bag.write(names.GOAL_TOPIC, 100, serialize_message(pose_msg(GOAL)))
        assert bag.write(names.PLANNER_POKE_SEQUENCE_TOPIC, 200, serialize_message(sequence))
        assert bag.write(names.EXECUTOR_STATUS_TOPIC, 300,
                         serialize_message(status_msg(ExecutorState.SUCCEEDED, pokes=2)))
        with pytest.raises(BagWriterError, match='not added'):
            bag.write(names.JOINT_STATES_TOPIC, 400, b'')
        with pytest.raises(BagWriterError, match='already in the bag'):
            bag.add_topic(names.GOAL_TOPIC, 'geometry_msgs/msg/PoseStamped')
        with pytest.raises(BagWriterError, match='not a ROS 2 Jazzy message type'):
            bag.add_topic('/other', 'no_such_msgs/msg/Nothing')
        assert bag.counts() == {names.GOAL_TOPIC: 1, names.PLANNER_POKE_SEQUENCE_TOPIC: 1,
                                names.EXECUTOR_STATUS_TOPIC: 1}
    assert bag.closed and not bag.close()
    assert not bag.write(names.GOAL_TOPIC, 500, serialize_message(pose_msg(GOAL)))

    found = read_bag(bag_dir)
    (t_goal, goal), = found[names.GOAL_TOPIC]
    assert t_goal == 100 and goal.header.frame_id == 'world'
    assert (goal.header.stamp.sec, goal.header.stamp.nanosec) == (STAMP.sec, STAMP.nanosec)
    assert planar(goal) == planar(pose_msg(GOAL))  # CDR carries float64 bit-exactly
    (_, decoded), = found[names.PLANNER_POKE_SEQUENCE_TOPIC]
    assert [action_numbers(a) for a in poke_sequence_to_actions(decoded)] == \
        [pytest.approx(action_numbers(a)) for a in PLAN.actions]
    (_, status), = found[names.EXECUTOR_STATUS_TOPIC]
    assert status.message == 'SUCCEEDED'
    assert {kv.key: kv.value for kv in status.values}['pokes_executed'] == '2'


@pytest.mark.unit
def test_bag_writer_refuses_an_existing_directory(tmp_path):
    with pytest.raises(BagWriterError, match='exists already'):
        BagWriter(tmp_path)


@pytest.mark.unit
def test_bag_writer_stores_metadata_where_rosbag2_tools_read_it(tmp_path):
    bag_dir = tmp_path / 'bag'
    with BagWriter(bag_dir) as bag:
        bag.set_metadata('pokerrt.note', 'first')
        bag.set_metadata('pokerrt.note', 'multi\nline: text')  # the last value wins
        bag.set_metadata('pokerrt.other', '')
    assert custom_data(bag_dir) == {'pokerrt.note': 'multi\nline: text', 'pokerrt.other': ''}
    with pytest.raises(BagWriterError, match='is closed'):
        bag.set_metadata('pokerrt.late', 'x')


# --- the bag's metadata -------------------------------------------------------------------

@pytest.mark.unit
def test_stored_parameters_are_a_parameter_file_that_reads_back_the_same(tmp_path):
    values = {'scenario': 's1', 'real_time_factor': 0.0, 'disturbance.enabled': True,
              'disturbance.seed': 4, 'topics': ['/a', '/b'], 'limits': [1.5, 2.5],
              'gain': 1.0, 'gain.extra': 2}  # 'gain.extra' lies below another parameter
    ((key, text),) = parameters_metadata('/sim_bridge_node', values).items()
    assert key == parameters_key('/sim_bridge_node') == 'pokerrt.parameters/sim_bridge_node'
    assert yaml.safe_load(text)['/sim_bridge_node']['ros__parameters']['disturbance'] == \
        {'enabled': True, 'seed': 4}  # nested, as `ros2 param dump` writes them
    params_file = tmp_path / 'sim_bridge.yaml'
    params_file.write_text(text)
    # A node started with `--ros-args --params-file` (rcl's parser) gets the same values.
    context, domain = rclpy.Context(), reserve_domain_id()
    rclpy.init(context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO,
               args=['--ros-args', '--params-file', str(params_file)])
    try:
        node = rclpy.create_node('sim_bridge_node', context=context,
                                 automatically_declare_parameters_from_overrides=True)
        loaded = {name: node.get_parameter(name).value for name in values}
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        release_domain_id(domain)
    assert loaded == values
    assert RunMetadata.from_custom_data({key: text}).parameters == {'/sim_bridge_node': values}


@pytest.mark.unit
def test_recording_metadata_says_which_version_recorded_and_when():
    started = datetime(2025, 1, 1, 12, 0, 0, 123000, tzinfo=timezone.utc)
    entries = recording_metadata(started)
    package_xml = Path(__file__).resolve().parents[1] / 'package.xml'
    assert f'<version>{entries[VERSION_KEY]}</version>' in package_xml.read_text()
    head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=package_xml.parent,
                          capture_output=True, text=True, check=True).stdout.strip()
    assert head in entries[GIT_KEY]  # this test runs in a git checkout
    assert datetime.fromisoformat(entries[STARTED_KEY]) == started
    metadata = RunMetadata.from_custom_data(entries)
    assert metadata.version_text() == f'{entries[VERSION_KEY]} (git {entries[GIT_KEY]})'


@pytest.mark.unit
def test_the_stored_scenario_is_the_scenario_file_itself():
    entries = scenario_metadata('s1')
    assert entries[SCENARIO_KEY] == resolve_scenario_path('s1').read_text()
    scenario = RunMetadata.from_custom_data(entries).scenario('the test bag')
    assert scenario == dataclasses.replace(load_scenario('s1'), source='the test bag')
    with pytest.raises(ScenarioError, match='no-such-scenario.yaml'):
        scenario_metadata('/nowhere/no-such-scenario.yaml')


# --- recorder_node, as an installed executable --------------------------------------------

@pytest.fixture
def recorder(tmp_path):
    """A running recorder_node writing tmp_path/bag: (stack, process, bag directory)."""
    bag_dir = tmp_path / 'bag'
    with Stack(log_dir=tmp_path / 'logs') as stack:
        process = stack.start(NodeSpec('poke_planner', 'recorder_node',
                                       parameters={'output': str(bag_dir)}))
        yield stack, process, bag_dir


@pytest.fixture
def publisher_node(recorder, monkeypatch):
    """A node in a private rclpy Context, in the recorder's DDS domain."""
    stack, _, _ = recorder
    monkeypatch.setenv('ROS_DOMAIN_ID', str(stack.domain_id))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('recording_test_publisher', context=context)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def recorder_saw(stack: Stack, topic: str) -> bool:
    return f'first message on {topic}' in stack.log_text('recorder_node')


def publish_until_recorded(stack: Stack, publisher, msg) -> None:
    """Publish `msg` until the recorder logs the topic's first message (retry every 2 s).

    A reliable volatile sample sent before the recorder has matched this publisher on its
    side may be skipped; once one has arrived, later samples are delivered reliably.
    """
    deadline = time.monotonic() + SETTLE_S
    while time.monotonic() < deadline:
        publisher.publish(msg)
        if wait_for(lambda: recorder_saw(stack, publisher.topic_name), timeout=2.0):
            return
    pytest.fail(f'recorder_node never logged a message on {publisher.topic_name}:\n'
                f'{stack.log_text("recorder_node")}')


@pytest.mark.stack
@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_recorder_node_writes_a_complete_bag_until_signalled(recorder, publisher_node, signum):
    stack, process, bag_dir = recorder
    topics = (names.GOAL_TOPIC, names.OBJECT_POSE_TOPIC, names.PLANNER_PATH_TOPIC,
              names.PLANNER_POKE_SEQUENCE_TOPIC, names.EXECUTOR_STATUS_TOPIC)
    pubs = {t: publisher_node.create_publisher(TOPIC_TYPES[t], t, qos_for(t)) for t in topics}
    assert wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()),
                    timeout=SETTLE_S), stack.log_text('recorder_node')

    publish_until_recorded(stack, pubs[names.GOAL_TOPIC], pose_msg(GOAL))
    probe = PlanarPose(0.5, 0.0, 0.0)
    publish_until_recorded(stack, pubs[names.OBJECT_POSE_TOPIC], pose_msg(probe))
    track = [PlanarPose(0.5 + 0.02 * k, 0.01 * k, 0.05 * k) for k in range(1, 6)]
    for pose in track:
        pubs[names.OBJECT_POSE_TOPIC].publish(pose_msg(pose))
    # The recorder's reader has acknowledged the whole track before it is stopped.
    assert pubs[names.OBJECT_POSE_TOPIC].wait_for_all_acked(Duration(seconds=SETTLE_S))
    # Latched topics reach the recorder whenever it matches; one publication each.
    pubs[names.PLANNER_PATH_TOPIC].publish(plan_to_path(PLAN, STAMP, HALF_HEIGHT))
    pubs[names.PLANNER_POKE_SEQUENCE_TOPIC].publish(plan_to_poke_sequence(PLAN, STAMP))
    pubs[names.EXECUTOR_STATUS_TOPIC].publish(status_msg(ExecutorState.EXECUTING, pokes=1))
    assert wait_for(lambda: all(recorder_saw(stack, t) for t in topics), timeout=SETTLE_S), \
        stack.log_text('recorder_node')

    os.killpg(process.pid, signum)
    assert process.wait(timeout=SETTLE_S) == 0
    log = stack.log_text('recorder_node')
    assert f'closed bag {bag_dir}' in log and 'Traceback' not in log, log

    found = read_bag(bag_dir)  # opens only with metadata.yaml, which close() writes
    goals = [planar(m) for _, m in found[names.GOAL_TOPIC]]
    assert goals and all(g == planar(pose_msg(GOAL)) for g in goals)
    poses = [planar(m) for _, m in found[names.OBJECT_POSE_TOPIC]]
    expected_track = [planar(pose_msg(p)) for p in track]
    assert poses[-len(track):] == expected_track
    assert all(p == planar(pose_msg(probe)) for p in poses[:-len(track)])
    (_, path), = found[names.PLANNER_PATH_TOPIC]
    assert [planar(p) for p in path.poses] == [planar(pose_msg(p)) for p in PLAN.poses]
    (_, sequence), = found[names.PLANNER_POKE_SEQUENCE_TOPIC]
    assert (sequence.header.stamp.sec, sequence.header.stamp.nanosec) == (STAMP.sec,
                                                                          STAMP.nanosec)
    assert [action_numbers(a) for a in poke_sequence_to_actions(sequence)] == \
        [pytest.approx(action_numbers(a)) for a in PLAN.actions]
    (_, status), = found[names.EXECUTOR_STATUS_TOPIC]
    assert status.message == 'EXECUTING'
    assert {kv.key: kv.value for kv in status.values}['pokes_executed'] == '1'
    receive_times = [t for messages in found.values() for t, _ in messages]
    assert all(abs(t - time.time_ns()) < 120e9 for t in receive_times)  # receive time, not stamp
    # The logs and the health of the nodes, the recorder's own among them.
    assert any(log.name == 'recorder_node' and log.msg.startswith('recording ')
               for _, log in found[names.ROSOUT_TOPIC])
    assert any(status.name == 'recorder_node' and status.message == 'recording'
               for _, health in found[names.DIAGNOSTICS_TOPIC] for status in health.status)
    # Without stack nodes, the metadata says what recorded and when; no parameters, no scenario.
    metadata = RunMetadata.from_custom_data(custom_data(bag_dir))
    assert metadata.version and metadata.recording_started
    assert (metadata.parameters, metadata.scenario_text) == ({}, '')


@pytest.mark.stack
def test_recorder_node_refuses_an_existing_output(tmp_path):
    with Stack(log_dir=tmp_path / 'logs') as stack:
        process = stack.start(NodeSpec('poke_planner', 'recorder_node',
                                       parameters={'output': str(tmp_path)}))
        assert process.wait(timeout=SETTLE_S) == 1
        assert 'exists already' in stack.log_text('recorder_node')


# --- run_report ---------------------------------------------------------------------------

def graph_msg(poses: list[PlanarPose]) -> MarkerArray:
    """The planner's markers of a chain-shaped graph through `poses`."""
    graph = GraphSnapshot(poses=tuple(poses), parents=tuple(range(-1, len(poses) - 1)),
                          path=tuple(range(len(poses))))
    return graph_markers(graph, load_scenario('s1').goal, STAMP, HALF_HEIGHT)


S = 1_000_000_000
REPLAN = PokePlan(actions=(POKE,), poses=(PlanarPose(0.70, -0.05, 0.2), GOAL))
TIMELINE = [
    (0, names.EXECUTOR_STATUS_TOPIC,  # the end of an earlier goal
     status_msg(ExecutorState.CANCELED, pokes=3, planning=9.0, execution=9.0)),
    (0, names.GOAL_TOPIC, pose_msg(GOAL)),
    (1 * S, names.EXECUTOR_STATUS_TOPIC, status_msg(ExecutorState.PLANNING)),
    (2 * S, names.PLANNER_GRAPH_TOPIC, graph_msg(PLAN.poses[:2])),  # superseded
    (3 * S, names.PLANNER_GRAPH_TOPIC, graph_msg(PLAN.poses)),
    (3 * S, names.PLANNER_PATH_TOPIC, plan_to_path(PLAN, STAMP, HALF_HEIGHT)),
    (4 * S, names.EXECUTOR_STATUS_TOPIC, status_msg(ExecutorState.EXECUTING, planning=0.5)),
    (5 * S, names.OBJECT_POSE_TOPIC, pose_msg(PlanarPose(0.5, 0.0, 0.0))),
    (6 * S, names.OBJECT_POSE_TOPIC, pose_msg(PlanarPose(0.70, -0.05, 0.2))),
    (6 * S, names.EXECUTOR_STATUS_TOPIC,
     status_msg(ExecutorState.EXECUTING, pokes=1, planning=0.5, execution=1.0, error=0.07,
                yaw_error=0.1)),
    (7 * S, names.EXECUTOR_STATUS_TOPIC,  # the arm refused poke 2
     status_msg(ExecutorState.REPLANNING, pokes=1, planning=0.5, execution=1.0, error=0.07,
                yaw_error=0.1)),
    (8 * S, names.PLANNER_GRAPH_TOPIC, graph_msg(REPLAN.poses)),
    (8 * S, names.PLANNER_PATH_TOPIC, plan_to_path(REPLAN, ns_to_stamp(8 * S), HALF_HEIGHT)),
    (9 * S, names.OBJECT_POSE_TOPIC, pose_msg(PlanarPose(0.84, 0.09, 0.28))),
    (10 * S, names.EXECUTOR_STATUS_TOPIC,
     status_msg(ExecutorState.SUCCEEDED, pokes=2, replans=1, planning=0.75, execution=2.5,
                error=0.012, yaw_error=0.03)),
]
"""A short s1 run with one replan, after the end of an earlier goal."""
EXECUTOR_PARAMETERS = {'replan_position_m': 0.05, 'replan_yaw_deg': 10.0, 'max_replans': 5}
STARTED = datetime(2025, 1, 1, 12, 0, tzinfo=timezone.utc)


def write_bag(bag_dir: Path, metadata: dict[str, str]) -> Path:
    """The TIMELINE as a bag written with BagWriter, with `metadata` as its custom_data."""
    with BagWriter(bag_dir) as bag:
        for topic in dict.fromkeys(topic for _, topic, _ in TIMELINE):
            bag.add_topic(topic, message_type_name(TOPIC_TYPES[topic]))
        for t, topic, msg in TIMELINE:
            bag.write(topic, t, serialize_message(msg))
        for key, value in metadata.items():
            bag.set_metadata(key, value)
    return bag_dir


@pytest.fixture
def run_bag(tmp_path):
    """The run's bag as recorder_node writes it: with the scenario and the nodes' parameters,
    in a directory whose name says nothing."""
    return write_bag(tmp_path / 'my_run', {
        **recording_metadata(STARTED), **scenario_metadata('s1'),
        **parameters_metadata('/executor_node', EXECUTOR_PARAMETERS),
        **parameters_metadata('/sim_bridge_node', {'scenario': 's1'})})


@pytest.fixture
def old_bag(tmp_path):
    """The run's bag as the recorder wrote it before it stored metadata, named by the demo."""
    return write_bag(tmp_path / '20250101-120000-s1', {})


@pytest.mark.unit
def test_read_run_decodes_plans_graphs_replans_pokes_outcome_and_metadata(run_bag):
    record = run_report.read_run(run_bag)
    assert xy_yaw(record.goal) == pytest.approx(xy_yaw(GOAL))
    assert [p for _, p in record.object_poses][-1] == record.final_pose
    assert record.final_pose.x == pytest.approx(0.84)
    assert len(record.plans) == 2
    assert [xy_yaw(p) for p in record.plans[0]] == [pytest.approx(xy_yaw(p)) for p in PLAN.poses]
    assert [len(edges) for edges in record.graphs] == [2, 1]  # the last graph of each plan
    assert record.graphs[1] == (((0.70, -0.05), (GOAL.x, GOAL.y)),)
    (replan_pose,) = record.replan_poses
    assert (replan_pose.x, replan_pose.y) == pytest.approx((0.70, -0.05))
    o = record.outcome
    assert (o.state, o.pokes_executed, o.replans) == ('SUCCEEDED', 2, 1)
    assert o.task_time_s == pytest.approx(3.25) and o.position_error_m == pytest.approx(0.012)
    assert record.topic_counts[names.OBJECT_POSE_TOPIC] == 3
    assert record.topic_counts[names.EXECUTOR_STATUS_TOPIC] == 6
    # Per poke of the last goal: errors after it, planning before it, its execution.
    first, second = record.pokes
    assert (first.number, first.replanned, second.number, second.replanned) == \
        (1, True, 2, False)
    assert (first.position_error_m, first.yaw_error_rad) == pytest.approx((0.07, 0.1))
    assert (second.position_error_m, second.yaw_error_rad) == pytest.approx((0.012, 0.03))
    assert (first.planning_time_s, first.execution_time_s) == pytest.approx((0.5, 1.0))
    assert (second.planning_time_s, second.execution_time_s) == pytest.approx((0.25, 1.5))
    assert record.metadata.parameters['/executor_node'] == EXECUTOR_PARAMETERS
    assert record.metadata.parameter('replan_position_m') == 0.05
    assert record.metadata.recording_started == '2025-01-01T12:00:00.000+00:00'

    lines = run_report.summary_lines(record)
    assert 'outcome: SUCCEEDED (succeeded for the test)' in lines
    assert 'pokes executed: 2' in lines and 'replans: 1' in lines
    assert 'task time: 3.250 s (planning + execution)' in lines
    assert 'position error: 0.0120 m' in lines
    assert '  poke 1: 0.0700 m, 0.1000 rad; 0.500 s, 1.000 s, then replanned' in lines
    assert '  poke 2: 0.0120 m, 0.0300 rad; 0.250 s, 1.500 s' in lines
    assert 'parameters stored: /executor_node, /sim_bridge_node' in lines
    assert f'  {names.PLANNER_GRAPH_TOPIC}: 3' in lines


def png_size(path: Path) -> tuple[int, int]:
    """Width and height in pixels, from the PNG's header."""
    data = path.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    return struct.unpack('>II', data[16:24])


@pytest.mark.unit
def test_draw_run_draws_the_top_view_with_the_per_poke_panels_beside_it(run_bag, tmp_path):
    out = run_report.draw_run(run_report.read_run(run_bag), load_scenario('s1'),
                              tmp_path / 'picture.png')
    width, height = png_size(out)
    assert (width, height) == (1350, 700)  # 900 x 700 px of top view, 450 px of panels


@pytest.mark.unit
def test_main_needs_nothing_but_the_bag(run_bag, capsys):
    assert run_report.main([str(run_bag)]) == 0  # the scenario stored in the bag
    out = capsys.readouterr().out
    assert 'scenario: s1 (stored in the bag, recorded from ' in out
    assert 'recorded: 2025-01-01T12:00:00.000+00:00 by poke_planner ' in out
    assert 'outcome: SUCCEEDED' in out
    assert png_size(run_bag.with_name(run_bag.name + '.png'))[0] > 0


@pytest.mark.unit
def test_main_reads_an_older_bag_by_its_name_and_says_so(old_bag, capsys):
    assert run_report.main([str(old_bag)]) == 0
    out = capsys.readouterr().out
    assert ("scenario: s1 (the bag stores no scenario (an older recorder's bag): 's1' from its "
            'directory name)') in out
    assert png_size(old_bag.with_name(old_bag.name + '.png'))[0] > 0


@pytest.mark.unit
@pytest.mark.parametrize('case', ['missing', 'not_a_bag', 'corrupt', 'truncated', 'unnamed',
                                  'bad_scenario', 'bad_parameters', 'unparsable_parameters'])
def test_main_rejects_bad_input_with_exit_code_2(tmp_path, old_bag, capsys, case):
    (tmp_path / 'empty').mkdir()
    bag_dir = {'missing': tmp_path / 'nothing-here', 'not_a_bag': tmp_path / 'empty',
               'unnamed': tmp_path / 'my_run'}.get(case, old_bag)
    if case == 'corrupt':
        (old_bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: [')
    elif case == 'truncated':
        mcap = old_bag / f'{old_bag.name}.mcap'
        mcap.write_bytes(mcap.read_bytes()[:-100])
    elif case == 'unnamed':
        old_bag.rename(bag_dir)
    elif case in ('bad_scenario', 'bad_parameters', 'unparsable_parameters'):
        key, text = {'bad_scenario': (SCENARIO_KEY, 'name: s1\ntable: ['),
                     'bad_parameters': (parameters_key('/executor_node'), '[1, 2]'),
                     'unparsable_parameters': (parameters_key('/executor_node'), 'no: [yaml'),
                     }[case]
        bag_dir = write_bag(tmp_path / case, {key: text})
    with pytest.raises(SystemExit) as exit_info:
        run_report.main([str(bag_dir)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    expected = {'missing': 'does not exist', 'not_a_bag': 'has no metadata.yaml',
                'corrupt': 'is not a readable rosbag2 bag',
                'truncated': 'is not a readable rosbag2 bag',
                'unnamed': 'cannot tell the scenario: the bag stores none',
                'bad_scenario': '(custom_data pokerrt.scenario): invalid YAML',
                'bad_parameters': 'is not a parameter file of /executor_node',
                'unparsable_parameters':
                    "custom_data 'pokerrt.parameters/executor_node' is not YAML",
                }[case]
    assert expected in err and 'Traceback' not in err
