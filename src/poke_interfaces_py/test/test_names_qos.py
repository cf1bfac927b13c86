"""Names and QoS profiles match SPEC §5 and the latching rules."""
import subprocess
import sys

import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

import poke_interfaces_py
from poke_interfaces_py import names, qos

pytestmark = pytest.mark.unit

SPEC_NAMES = {
    'GOAL_TOPIC': '/poke/goal',
    'OBJECT_POSE_TOPIC': '/poke/object_pose',
    'JOINT_STATES_TOPIC': '/joint_states',
    'PLAN_POKE_SERVICE': '/poke_planner/plan_poke',
    'PLANNER_PATH_TOPIC': '/poke_planner/path',
    'PLANNER_POKE_SEQUENCE_TOPIC': '/poke_planner/poke_sequence',
    'PLANNER_STATUS_TOPIC': '/poke_planner/status',
    'PLANNER_GRAPH_TOPIC': '/poke_planner/graph',
    'EXECUTOR_STATUS_TOPIC': '/poke_executor/status',
    'EXECUTOR_CANCEL_SERVICE': '/poke_executor/cancel',
    'SIM_RESET_SERVICE': '/poke_sim/reset',
    'STRIKE_TOPIC': '/poke_sim/strike',
    'STRIKE_STATUS_TOPIC': '/poke_sim/strike_status',
    'PLANNER_CANCEL_SERVICE': '/poke_planner/cancel',
    'DIAGNOSTICS_TOPIC': '/diagnostics',
    'ROSOUT_TOPIC': '/rosout',
    'CLOCK_TOPIC': '/clock',
    'SCENE_TOPIC': '/poke_sim/scene',
    'OBJECT_MARKER_TOPIC': '/poke_sim/object_marker',
}


@pytest.mark.parametrize(('constant', 'value'), sorted(SPEC_NAMES.items()))
def test_name_matches_spec(constant, value):
    assert getattr(names, constant) == value


def test_world_frame():
    assert names.WORLD_FRAME == 'world'


def test_topics_and_services_are_complete_and_distinct():
    listed = names.TOPICS + names.SERVICES
    assert sorted(listed) == sorted(SPEC_NAMES.values())
    assert len(set(listed)) == len(listed)


def test_status_key_vocabulary():
    assert names.PLANNER_STATUS_KEYS == (
        'result', 'reason', 'planning_time_s', 'num_pokes', 'num_nodes')
    assert names.EXECUTOR_STATUS_KEYS == (
        'state', 'reason', 'pokes_executed', 'replans', 'planning_time_s',
        'execution_time_s', 'position_error_m', 'yaw_error_rad')
    assert names.STRIKE_STATUS_KEYS == ('strike_id', 'state', 'reason')
    for keys in (names.PLANNER_STATUS_KEYS, names.EXECUTOR_STATUS_KEYS,
                 names.STRIKE_STATUS_KEYS + names.STRIKE_FINAL_POSE_KEYS):
        assert isinstance(keys, tuple)
        assert len(set(keys)) == len(keys)


def _settings(profile):
    return (profile.reliability, profile.durability, profile.history, profile.depth)


@pytest.mark.parametrize(('profile', 'durability', 'depth'), [
    (qos.LATCHED, DurabilityPolicy.TRANSIENT_LOCAL, 1),
    (qos.STATUS, DurabilityPolicy.VOLATILE, 50),
    (qos.POSE_STREAM, DurabilityPolicy.VOLATILE, 10),
    (qos.COMMAND, DurabilityPolicy.VOLATILE, 10),
    (qos.HEALTH, DurabilityPolicy.VOLATILE, 10),
])
def test_profile_settings(profile, durability, depth):
    assert _settings(profile) == (
        ReliabilityPolicy.RELIABLE, durability, HistoryPolicy.KEEP_LAST, depth)


@pytest.mark.parametrize(('topic', 'profile'), [
    (names.PLANNER_PATH_TOPIC, qos.LATCHED),
    (names.PLANNER_POKE_SEQUENCE_TOPIC, qos.LATCHED),
    (names.PLANNER_GRAPH_TOPIC, qos.LATCHED),
    (names.EXECUTOR_STATUS_TOPIC, qos.LATCHED),
    (names.SCENE_TOPIC, qos.LATCHED),
    (names.PLANNER_STATUS_TOPIC, qos.STATUS),
    (names.STRIKE_STATUS_TOPIC, qos.STATUS),
    (names.OBJECT_POSE_TOPIC, qos.POSE_STREAM),
    (names.JOINT_STATES_TOPIC, qos.POSE_STREAM),
    (names.OBJECT_MARKER_TOPIC, qos.POSE_STREAM),
    (names.GOAL_TOPIC, qos.COMMAND),
    (names.STRIKE_TOPIC, qos.COMMAND),
    (names.DIAGNOSTICS_TOPIC, qos.HEALTH),
    (names.ROSOUT_TOPIC, qos.ROSOUT),
    (names.CLOCK_TOPIC, qos.CLOCK),
])
def test_topic_profile(topic, profile):
    assert qos.qos_for(topic) is profile


def test_every_topic_has_a_profile():
    assert set(qos.TOPIC_QOS) == set(names.TOPICS)


def test_unknown_topic_has_no_profile():
    with pytest.raises(KeyError, match='/chatter'):
        qos.qos_for('/chatter')


def test_package_exports_resolve():
    for name in poke_interfaces_py.__all__:
        assert getattr(poke_interfaces_py, name) is not None
    assert poke_interfaces_py.GOAL_TOPIC == names.GOAL_TOPIC
    assert poke_interfaces_py.LATCHED is qos.LATCHED
    with pytest.raises(AttributeError):
        poke_interfaces_py.no_such_name  # noqa: B018


def test_domain_types_load_without_rclpy_or_messages():
    """ROS-free libraries import domain types through the package without loading ROS."""
    code = ('import sys; from poke_interfaces_py import PlanarPose, PokePlan; '
            'import poke_interfaces_py.scenario; '
            "assert not {'rclpy', 'geometry_msgs'} & set(sys.modules)")
    subprocess.run([sys.executable, '-c', code], check=True, timeout=120)
