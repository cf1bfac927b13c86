"""sim_bridge_node as the installed executable in its own process, seen only over ROS.

Each running node gets its own DDS domain and a client on a private rclpy Context; every
wait is a spin_once loop bounded by a deadline.
"""
from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from conftest import close, start_client
from poke_interfaces_py.conversions import ns_to_stamp
from poke_interfaces_py.domain import PlanarPose, PokeAction, StrikeState
from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.names import WORLD_FRAME
from poke_interfaces_py.scenario_loader import load_scenario
from poke_interfaces_py.strike_interface import final_pose_of, strike_to_msg
from poke_interfaces_py.validation import validate_pose_stamped
from poke_planner.tools.launcher import SIM_BRIDGE, NodeSpec
from poke_planner.tools.stack_client import StackClient

pytestmark = pytest.mark.stack

SCENARIO = load_scenario('s1')
START = SCENARIO.object.start
SIZE = SCENARIO.object.size
HALF_HEIGHT = SCENARIO.object.half_height
MINUS_X_FACE = 2  # striking it pushes the object along +x, radially away from robot 1
PHASES = [StrikeState.ACCEPTED, StrikeState.MOVING, StrikeState.STRIKING,
          StrikeState.RETRACTING, StrikeState.DONE]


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
