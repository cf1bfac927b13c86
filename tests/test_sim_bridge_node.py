"""sim_bridge_node as the installed executable in its own process, seen only over ROS.

Each running node gets its own DDS domain and a client on a private rclpy Context; every
wait is a spin_once loop bounded by a deadline.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from conftest import close, start_client
from poke_interfaces_py.conversions import ns_to_stamp, stamp_to_ns
from poke_interfaces_py.domain import PlanarPose, PokeAction, StrikeState
from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.names import (
    CLOCK_TOPIC, JOINT_STATES_TOPIC, OBJECT_MARKER_TOPIC, SCENE_TOPIC, WORLD_FRAME,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario_loader import load_scenario
from poke_interfaces_py.strike_interface import final_pose_of, refused_max_speed_of, strike_to_msg
from poke_interfaces_py.validation import validate_pose_stamped
from poke_planner.tools.launcher import SIM_BRIDGE, NodeSpec
from poke_planner.tools.stack_client import StackClient
from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.sim_bridge_node import CLOCK_PERIOD_NS
from poke_sim_bridge.world import PokeWorld

pytestmark = pytest.mark.stack

SCENARIO = load_scenario('s1')
START = SCENARIO.object.start
SIZE = SCENARIO.object.size
HALF_HEIGHT = SCENARIO.object.half_height
MINUS_X_FACE = 2  # striking it pushes the object along +x, radially away from robot 1
PHASES = [StrikeState.ACCEPTED, StrikeState.MOVING, StrikeState.STRIKING,
          StrikeState.RETRACTING, StrikeState.DONE]
Received = list[tuple[float, Any]]
"""Messages of one topic with their monotonic receive times."""


def poke(speed: float, pose: PlanarPose = START) -> PokeAction:
    return face_poke(pose, SIZE, MINUS_X_FACE, speed, d_extend=0.03, height=HALF_HEIGHT)


def bridge_spec(**parameters: object) -> dict[str, NodeSpec]:
    """A sim bridge on s1, as fast as possible unless overridden."""
    return {SIM_BRIDGE: NodeSpec('poke_sim_bridge', SIM_BRIDGE, parameters={
        'scenario': 's1', 'real_time_factor': 0.0, **parameters})}


@pytest.fixture(scope='module')
def bridge(tmp_path_factory: pytest.TempPathFactory) -> Iterator[StackClient]:
    """One sim bridge shared by the module's tests, and the client connected to it."""
    client = start_client(tmp_path_factory.mktemp('sim_bridge'), bridge_spec())
    yield client
    close(client)


@pytest.fixture
def at_start(bridge: StackClient) -> StackClient:
    """The shared bridge, reset: the object at the scenario start, the arm stowed."""
    assert bridge.reset().success
    bridge.wait_pose_near(START, 1e-6)
    return bridge


@pytest.fixture
def listen(bridge: StackClient) -> Iterator[Callable[[type, str], Received]]:
    """`listen(type, topic)`: what arrives on `topic` from now on (its contract QoS), until
    the end of the test."""
    subscriptions = []

    def start(msg_type: type, topic: str) -> Received:
        received: Received = []
        subscriptions.append(bridge.node.create_subscription(
            msg_type, topic, lambda msg: received.append((time.monotonic(), msg)),
            qos_for(topic)))
        return received

    yield start
    for subscription in subscriptions:
        bridge.node.destroy_subscription(subscription)


def replayed(action: PokeAction) -> tuple[float, PlanarPose]:
    """The simulated seconds and the resting pose of `action` struck from the start of s1, in
    a world of this process (a poke is a pure function of the resting pose and the action)."""
    with PokeWorld(SCENARIO, robots='all') as world:
        outcome = PokeSimulator(world).execute(action)
    return outcome.sim_time, outcome.final_pose


def test_object_pose_streams_at_30_hz_in_world_at_the_start(at_start):
    at_start.poses.clear()
    assert at_start.spin_until(lambda: bool(at_start.poses))
    first = at_start.poses[0][0]
    at_start.spin_until(lambda: at_start.poses[-1][0] - first >= 1.0, timeout=5.0)
    window = at_start.poses[-1][0] - first
    rate = (len(at_start.poses) - 1) / window
    assert rate >= 30.0, f'{len(at_start.poses)} poses in {window:.2f} s'
    for _, msg in at_start.poses:
        assert msg.header.frame_id == WORLD_FRAME
        assert msg.pose.position.z == pytest.approx(HALF_HEIGHT)
        assert validate_pose_stamped(msg).distance_to(START) < 1e-6


def test_joint_states_name_the_seven_panda_joints(bridge, listen):
    joints = listen(JointState, JOINT_STATES_TOPIC)
    assert bridge.spin_until(lambda: bool(joints))
    msg = joints[-1][1]
    assert list(msg.name) == [f'panda_joint{i}' for i in range(1, 8)]
    assert len(msg.position) == len(msg.velocity) == 7


def test_feasible_strike_reports_every_phase_and_moves_the_object_along_it(at_start):
    strike_id = at_start.strike(poke(0.5))
    done = at_start.wait_terminal(strike_id)
    assert at_start.states(strike_id) == PHASES, done.values.get('reason')
    end = final_pose_of(done)
    assert end.x - START.x > 0.02
    assert abs(end.y - START.y) < 0.1 * (end.x - START.x)
    at_start.wait_pose_near(end, 1e-6)  # the tracked pose agrees with the report


def test_strike_beyond_joint_velocity_limits_is_refused(at_start):
    strike_id = at_start.strike(poke(1.0))
    refused = at_start.wait_terminal(strike_id)
    assert at_start.states(strike_id) == [StrikeState.REFUSED]
    assert 'joint velocity' in refused.values['reason']
    assert 0.3 < refused_max_speed_of(refused) < 1.0  # the speed it could be made at


def test_unreachable_strike_is_refused_and_its_id_cannot_be_reused(at_start):
    far = PlanarPose(1.3 + SIZE[0] / 2.0, 0.0, 0.0)  # contact point at x = 1.3
    msg = strike_to_msg(poke(0.5, far), ns_to_stamp(0))
    strike_id = at_start.send(msg)
    refused = at_start.wait_terminal(strike_id)
    assert at_start.states(strike_id) == [StrikeState.REFUSED]
    assert refused.values['reason'].startswith('unreachable')
    at_start.strike_pub.publish(msg)  # the same stamp again
    assert at_start.spin_until(lambda: len(at_start.reports(strike_id)) == 2)
    assert at_start.reports(strike_id)[1].values['reason'] == 'duplicate strike_id'


def test_malformed_strike_is_refused_with_the_contract_error(bridge):
    msg = strike_to_msg(poke(0.5), ns_to_stamp(0))
    msg.joint_names = ['tip', 'tail']
    strike_id = bridge.send(msg)
    refused = bridge.wait_terminal(strike_id)
    assert bridge.states(strike_id) == [StrikeState.REFUSED]
    assert 'joint_names' in refused.values['reason']


def test_reset_puts_the_object_back_at_the_start(at_start):
    done = at_start.wait_terminal(at_start.strike(poke(0.5)))
    assert final_pose_of(done).distance_to(START) > 0.02
    response = at_start.reset()
    assert response.success, response.message
    at_start.wait_pose_near(START, 1e-6)


def test_strike_and_reset_while_busy_are_refused_and_ctrl_c_ends_the_strike(start_nodes):
    client = start_nodes(bridge_spec(real_time_factor=1.0))
    stack = client.stack
    first = client.strike(poke(0.5))
    assert client.spin_until(lambda: StrikeState.ACCEPTED in client.states(first))
    second = client.strike(poke(0.4))
    refused = client.wait_terminal(second)
    assert client.states(second) == [StrikeState.REFUSED]
    assert refused.values['reason'].startswith('busy')
    response = client.reset()
    assert not response.success and response.message.startswith('busy')
    assert not any(s.is_terminal for s in client.states(first))  # paced: still running
    started = time.monotonic()
    assert stack.stop('sim_bridge_node') == 0
    assert time.monotonic() - started < 3.0


def test_disturbed_bridge_publishes_noisy_poses_at_rest(start_nodes):
    parameters = {'disturbance.enabled': True, 'disturbance.seed': 7}
    client = start_nodes(bridge_spec(**parameters))
    assert client.spin_until(lambda: len(client.poses) >= 2)
    a, b = (validate_pose_stamped(msg) for _, msg in client.poses[-2:])
    assert a != b
    for pose in (a, b):
        assert pose.distance_to(START) < 0.01


def test_clock_is_the_simulated_timeline_a_full_speed_strike_takes_its_simulated_time(
        at_start, listen):
    action = poke(0.5)
    duration_s, resting = replayed(action)
    clock, joints = listen(Clock, CLOCK_TOPIC), listen(JointState, JOINT_STATES_TOPIC)
    assert at_start.spin_until(lambda: len(clock) >= 3)
    wall_before, sim_before = clock[-1][0], stamp_to_ns(clock[-1][1].clock)
    done = at_start.wait_terminal(at_start.strike(action))
    done_at = time.monotonic()
    assert final_pose_of(done).distance_to(resting) < 1e-9  # the bridge struck the same poke
    assert at_start.spin_until(lambda: clock[-1][0] >= done_at)
    wall_after, msg_after = next((t, m) for t, m in clock if t >= done_at)

    # /clock rose by the strike's simulated seconds (and the wall-paced moments around it)
    # while the wall, at real_time_factor 0, moved much less.
    sim_s = (stamp_to_ns(msg_after.clock) - sim_before) / 1e9
    wall_s = wall_after - wall_before
    slack_s = 3 * CLOCK_PERIOD_NS / 1e9
    assert duration_s - slack_s <= sim_s <= duration_s + wall_s + slack_s, (sim_s, wall_s)
    assert wall_s < duration_s / 2.0
    ticks = [stamp_to_ns(m.clock) for _, m in clock]
    assert all(a < b for a, b in zip(ticks, ticks[1:])), 'the clock went back or stood still'

    # The object's poses and the joint states are stamped on that timeline: the pose at rest
    # after the strike about its simulated end past `sim_before`, and both at times that
    # /clock then reaches.
    stamps = [stamp_to_ns(m.header.stamp) for _, m in at_start.poses]
    assert all(a < b for a, b in zip(stamps, stamps[1:]))
    at_start.wait_pose_near(resting, 1e-6)
    at_rest = stamp_to_ns(at_start.poses[-1][1].header.stamp)
    assert (at_rest - sim_before) / 1e9 >= duration_s - slack_s
    assert at_start.spin_until(lambda: stamp_to_ns(joints[-1][1].header.stamp) >= at_rest, 1.0)
    latest = max(at_rest, stamp_to_ns(joints[-1][1].header.stamp))
    assert at_start.spin_until(lambda: stamp_to_ns(clock[-1][1].clock) >= latest, 1.0)


def test_a_late_subscriber_gets_the_scene_and_the_object_box_follows_the_tracked_pose(
        at_start, listen):
    scenes = listen(MarkerArray, SCENE_TOPIC)  # the bridge published it when it started
    boxes = listen(Marker, OBJECT_MARKER_TOPIC)
    assert at_start.spin_until(lambda: bool(scenes) and len(boxes) >= 2)
    [(_, scene)] = scenes
    shapes = {(m.ns, m.id): m for m in scene.markers if m.action == Marker.ADD}
    assert {('table', 0), ('goal', 0), ('robots', 0), ('robots', 1), ('reach', 0)} <= set(shapes)
    goal = shapes[('goal', 0)]
    assert (goal.pose.position.x, goal.pose.position.y) == pytest.approx(SCENARIO.goal.position)
    assert goal.scale.x == pytest.approx(2.0 * SCENARIO.goal.tolerance)
    assert all(m.header.frame_id == WORLD_FRAME for m in scene.markers)

    box = boxes[-1][1]
    assert (box.header.frame_id, box.type) == (WORLD_FRAME, Marker.CUBE)
    assert (box.scale.x, box.scale.y, box.scale.z) == pytest.approx(SIZE)
    assert at_start.spin_until(lambda: any(stamp_to_ns(m.header.stamp) == stamp_to_ns(
        box.header.stamp) for _, m in at_start.poses))
    pose = next(m for _, m in at_start.poses
                if stamp_to_ns(m.header.stamp) == stamp_to_ns(box.header.stamp))
    assert (box.pose.position.x, box.pose.position.y, box.pose.position.z) == \
        (pose.pose.position.x, pose.pose.position.y, pose.pose.position.z)
    assert box.pose.orientation == pose.pose.orientation
