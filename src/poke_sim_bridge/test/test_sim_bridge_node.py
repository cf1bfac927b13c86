"""sim_bridge_node as the installed executable in its own process, seen only over ROS.

Each running node gets its own DDS domain and a client on a private rclpy Context; every
wait is a spin_once loop bounded by a deadline.
"""
from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from poke_interfaces_py.conversions import diagnostic_to_status, ns_to_stamp
from poke_interfaces_py.domain import PlanarPose, PokeAction, Status, StrikeState
from poke_interfaces_py.names import (
    JOINT_STATES_TOPIC, OBJECT_POSE_TOPIC, SIM_RESET_SERVICE, STRIKE_STATUS_TOPIC, STRIKE_TOPIC,
    WORLD_FRAME,
)
from poke_interfaces_py.qos import qos_for
from poke_interfaces_py.scenario_loader import load_scenario
from poke_interfaces_py.strike_interface import (
    final_pose_of, strike_id_of, strike_state_of, strike_to_msg,
)
from poke_interfaces_py.validation import validate_pose_stamped
from poke_planner.stack_launcher import NodeSpec, Stack, isolated_domain_id
from poke_sim_bridge.contour import face_poke

SCENARIO = load_scenario('s1')
START = SCENARIO.object.start
SIZE = SCENARIO.object.size
HALF_HEIGHT = SCENARIO.object.half_height
MINUS_X_FACE = 2  # striking it pushes the object along +x, radially away from robot 1
TIMEOUT = 30.0
PHASES = [StrikeState.ACCEPTED, StrikeState.MOVING, StrikeState.STRIKING,
          StrikeState.RETRACTING, StrikeState.DONE]


def poke(speed: float, pose: PlanarPose = START) -> PokeAction:
    return face_poke(pose, SIZE, MINUS_X_FACE, speed, d_extend=0.03, height=HALF_HEIGHT)


class BridgeClient:
    """Talks to one sim bridge from a private rclpy Context, recording what it hears."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('sim_bridge_test_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.poses: list[tuple[float, PoseStamped]] = []  # (receipt time, message)
        self.joint_states: list[JointState] = []
        self.statuses: list[Status] = []
        node = self.node
        node.create_subscription(PoseStamped, OBJECT_POSE_TOPIC,
                                 lambda m: self.poses.append((time.monotonic(), m)),
                                 qos_for(OBJECT_POSE_TOPIC))
        node.create_subscription(JointState, JOINT_STATES_TOPIC, self.joint_states.append,
                                 qos_for(JOINT_STATES_TOPIC))
        node.create_subscription(DiagnosticStatus, STRIKE_STATUS_TOPIC,
                                 lambda m: self.statuses.append(diagnostic_to_status(m)),
                                 qos_for(STRIKE_STATUS_TOPIC))
        self.strike_pub = node.create_publisher(MultiDOFJointTrajectory, STRIKE_TOPIC,
                                                qos_for(STRIKE_TOPIC))
        self.reset_client = node.create_client(Trigger, SIM_RESET_SERVICE)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def spin_until(self, condition: Callable[[], bool], timeout: float = TIMEOUT) -> bool:
        deadline = time.monotonic() + timeout
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return condition()

    def wait_connected(self) -> None:
        assert self.spin_until(lambda: bool(self.poses)
                               and self.strike_pub.get_subscription_count() > 0
                               and self.node.count_publishers(STRIKE_STATUS_TOPIC) > 0
                               and self.reset_client.service_is_ready()), \
            'sim bridge did not come up'

    def latest_pose(self) -> PlanarPose:
        return validate_pose_stamped(self.poses[-1][1])

    def send(self, msg: MultiDOFJointTrajectory) -> int:
        """Publish a strike command with a fresh stamp; its strike_id."""
        strike_id = time.time_ns()
        msg.header.stamp = ns_to_stamp(strike_id)
        self.strike_pub.publish(msg)
        return strike_id

    def strike(self, action: PokeAction) -> int:
        return self.send(strike_to_msg(action, ns_to_stamp(0)))

    def reports(self, strike_id: int) -> list[Status]:
        return [s for s in self.statuses if strike_id_of(s) == strike_id]

    def states(self, strike_id: int) -> list[StrikeState]:
        return [strike_state_of(s) for s in self.reports(strike_id)]

    def wait_terminal(self, strike_id: int) -> Status:
        assert self.spin_until(lambda: any(s.is_terminal for s in self.states(strike_id))), \
            f'no terminal status for strike {strike_id}: {self.states(strike_id)}'
        return self.reports(strike_id)[-1]

    def reset(self) -> Trigger.Response:
        future = self.reset_client.call_async(Trigger.Request())
        assert self.spin_until(future.done), 'reset not answered'
        return future.result()

    def wait_pose_near(self, pose: PlanarPose, tolerance: float) -> PlanarPose:
        """The first newly received pose within `tolerance` of `pose`, or fail."""
        self.poses.clear()
        assert self.spin_until(lambda: bool(self.poses)
                               and self.latest_pose().distance_to(pose) < tolerance), \
            f'object never at {pose}; last seen {self.poses and self.latest_pose()}'
        return self.latest_pose()


@contextlib.contextmanager
def running_bridge(log_dir: Path, domain_id: int,
                   **parameters: object) -> Iterator[tuple[Stack, BridgeClient]]:
    """A sim bridge on s1 (as fast as possible unless overridden) and a client connected to it."""
    spec = NodeSpec('poke_sim_bridge', 'sim_bridge_node',
                    parameters={'scenario': 's1', 'real_time_factor': 0.0, **parameters})
    with Stack(log_dir=log_dir, domain_id=domain_id) as stack, \
            pytest.MonkeyPatch.context() as env:
        env.setitem(os.environ, 'ROS_DOMAIN_ID', str(stack.domain_id))
        env.setitem(os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        stack.start(spec)
        client = BridgeClient()
        try:
            client.wait_connected()
            yield stack, client
        finally:
            client.close()


# The shared bridge and the per-test ones live at the same time: separate domains, half the
# range apart so that test runs with neighbouring process ids do not meet either.
SHARED_DOMAIN = isolated_domain_id()
OWN_DOMAIN = (SHARED_DOMAIN + 49) % 100 + 1


@pytest.fixture(scope='module')
def bridge(tmp_path_factory: pytest.TempPathFactory) -> Iterator[BridgeClient]:
    with running_bridge(tmp_path_factory.mktemp('sim_bridge'), SHARED_DOMAIN) as (_, client):
        yield client


@pytest.fixture
def at_start(bridge: BridgeClient) -> BridgeClient:
    """The shared bridge, reset: the object at the scenario start, the arm stowed."""
    assert bridge.reset().success
    bridge.wait_pose_near(START, 1e-6)
    return bridge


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


def test_joint_states_name_the_seven_panda_joints(bridge):
    bridge.joint_states.clear()
    assert bridge.spin_until(lambda: bool(bridge.joint_states))
    msg = bridge.joint_states[-1]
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


def test_strike_and_reset_while_busy_are_refused_and_ctrl_c_ends_the_strike(tmp_path):
    with running_bridge(tmp_path, OWN_DOMAIN, real_time_factor=1.0) as (stack, client):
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


def test_disturbed_bridge_publishes_noisy_poses_at_rest(tmp_path):
    parameters = {'disturbance.enabled': True, 'disturbance.seed': 7}
    with running_bridge(tmp_path, OWN_DOMAIN, **parameters) as (_, client):
        assert client.spin_until(lambda: len(client.poses) >= 2)
        a, b = (validate_pose_stamped(msg) for _, msg in client.poses[-2:])
        assert a != b
        for pose in (a, b):
            assert pose.distance_to(START) < 0.01
