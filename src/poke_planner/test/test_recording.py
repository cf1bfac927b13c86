"""Recording runs: BagWriter, the installed recorder_node under SIGTERM/SIGINT, run_report."""
import math
import os
import signal
import time
from dataclasses import astuple
from pathlib import Path

import pytest
import rclpy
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
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.recording import run_report
from poke_planner.recording.bag_writer import TYPESTORE, BagWriter, BagWriterError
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
               execution: float = 0.0, error: float = math.nan):
    return status_to_diagnostic(executor_status(
        state, f'{state.value.lower()} for the test', pokes, replans, planning, execution,
        error, error))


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


@pytest.fixture
def run_bag(tmp_path):
    """A bag of a short s1 run with one replan, written with BagWriter."""
    bag_dir = tmp_path / '20250101-120000-s1'
    replan = PokePlan(actions=(POKE,), poses=(PlanarPose(0.70, -0.05, 0.2), GOAL))
    s = 1_000_000_000
    timeline = [
        (0, names.GOAL_TOPIC, pose_msg(GOAL)),
        (1 * s, names.EXECUTOR_STATUS_TOPIC, status_msg(ExecutorState.PLANNING)),
        (2 * s, names.PLANNER_GRAPH_TOPIC, graph_msg(PLAN.poses[:2])),  # superseded
        (3 * s, names.PLANNER_GRAPH_TOPIC, graph_msg(PLAN.poses)),
        (3 * s, names.PLANNER_PATH_TOPIC, plan_to_path(PLAN, STAMP, HALF_HEIGHT)),
        (4 * s, names.EXECUTOR_STATUS_TOPIC, status_msg(ExecutorState.EXECUTING, planning=0.5)),
        (5 * s, names.OBJECT_POSE_TOPIC, pose_msg(PlanarPose(0.5, 0.0, 0.0))),
        (6 * s, names.OBJECT_POSE_TOPIC, pose_msg(PlanarPose(0.70, -0.05, 0.2))),
        (7 * s, names.EXECUTOR_STATUS_TOPIC,
         status_msg(ExecutorState.REPLANNING, pokes=1, planning=0.5, execution=1.0)),
        (8 * s, names.PLANNER_GRAPH_TOPIC, graph_msg(replan.poses)),
        (8 * s, names.PLANNER_PATH_TOPIC, plan_to_path(replan, ns_to_stamp(8 * s), HALF_HEIGHT)),
        (9 * s, names.OBJECT_POSE_TOPIC, pose_msg(PlanarPose(0.84, 0.09, 0.28))),
        (10 * s, names.EXECUTOR_STATUS_TOPIC,
         status_msg(ExecutorState.SUCCEEDED, pokes=2, replans=1, planning=0.75, execution=2.5,
                    error=0.012)),
    ]
    with BagWriter(bag_dir) as bag:
        for topic in dict.fromkeys(topic for _, topic, _ in timeline):
            bag.add_topic(topic, message_type_name(TOPIC_TYPES[topic]))
        for t, topic, msg in timeline:
            bag.write(topic, t, serialize_message(msg))
    return bag_dir


@pytest.mark.unit
def test_read_run_decodes_plans_graphs_replans_and_outcome(run_bag):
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
    assert record.topic_counts[names.EXECUTOR_STATUS_TOPIC] == 4

    lines = run_report.summary_lines(record)
    assert 'outcome: SUCCEEDED (succeeded for the test)' in lines
    assert 'pokes executed: 2' in lines and 'replans: 1' in lines
    assert 'task time: 3.250 s (planning + execution)' in lines
    assert 'position error: 0.0120 m' in lines
    assert f'  {names.PLANNER_GRAPH_TOPIC}: 3' in lines


@pytest.mark.unit
def test_draw_run_writes_a_png(run_bag, tmp_path):
    out = run_report.draw_run(run_report.read_run(run_bag), load_scenario('s1'),
                              tmp_path / 'picture.png')
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.unit
def test_main_prints_the_summary_and_writes_the_picture_next_to_the_bag(run_bag, capsys):
    assert run_report.main([str(run_bag)]) == 0  # scenario s1 from the directory name
    assert 'outcome: SUCCEEDED' in capsys.readouterr().out
    assert run_bag.with_name(run_bag.name + '.png').stat().st_size > 0


@pytest.mark.unit
@pytest.mark.parametrize('case', ['missing', 'not_a_bag', 'corrupt', 'unnamed'])
def test_main_rejects_bad_input_with_exit_code_2(tmp_path, run_bag, capsys, case):
    (tmp_path / 'empty').mkdir()
    if case == 'corrupt':
        (run_bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: [')
    bag_dir = {'missing': tmp_path / 'nothing-here', 'not_a_bag': tmp_path / 'empty',
               'corrupt': run_bag, 'unnamed': tmp_path / 'my_run'}[case]
    if case == 'unnamed':
        run_bag.rename(bag_dir)
    with pytest.raises(SystemExit) as exit_info:
        run_report.main([str(bag_dir)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    expected = {'missing': 'does not exist', 'not_a_bag': 'has no metadata.yaml',
                'corrupt': 'is not a readable rosbag2 bag',
                'unnamed': 'cannot tell the scenario'}[case]
    assert expected in err and 'Traceback' not in err
