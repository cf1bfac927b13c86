"""Round trips of every conversion, the exact poke-sequence encoding, and decode errors."""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Path
from trajectory_msgs.msg import MultiDOFJointTrajectory

from poke_interfaces_py.conversions import (
    POKE_JOINT_NAMES, bool_value, diagnostic_to_status, executor_status, float_value,
    format_value, int_value, ns_to_stamp, path_to_poses, plan_to_path, plan_to_poke_sequence,
    planar_pose_to_pose_stamped, planner_status, poke_sequence_to_actions,
    pose_stamped_to_planar_pose, quaternion_to_yaw, stamp_to_ns, status_to_diagnostic,
    yaw_to_quaternion,
)
from poke_interfaces_py.domain import (
    ExecutorState, Level, PlanarPose, PlanResult, PokeAction, PokePlan, Status,
)
from poke_interfaces_py.names import EXECUTOR_STATUS_KEYS, PLANNER_STATUS_KEYS
from poke_interfaces_py.validation import ContractError

from conversion_samples import (
    HALF_HEIGHT, STAMP, YAWS, assert_action_close, assert_pose_close, cdr_round_trip,
    sample_plan,
)

pytestmark = pytest.mark.unit

# --- time ---------------------------------------------------------------------------------

@pytest.mark.parametrize('ns', [0, 1, 999_999_999, 1_000_000_000, 1_700_000_000_123_456_789])
def test_stamp_ns_round_trip(ns):
    assert stamp_to_ns(ns_to_stamp(ns)) == ns


def test_stamp_to_ns_value():
    assert stamp_to_ns(STAMP) == 1_700_000_000_123_456_789


def test_negative_stamp_is_refused():
    with pytest.raises(ValueError, match='negative'):
        ns_to_stamp(-1)


# --- quaternions and poses ----------------------------------------------------------------

@pytest.mark.parametrize('yaw', YAWS)
def test_yaw_quaternion_round_trip(yaw):
    q = yaw_to_quaternion(yaw)
    assert (q.x, q.y) == (0.0, 0.0)
    assert math.hypot(q.z, q.w) == pytest.approx(1.0, abs=1e-15)
    back = quaternion_to_yaw(q)
    assert -math.pi <= back < math.pi
    assert PlanarPose(0, 0, back).yaw_error_to(PlanarPose(0, 0, yaw)) < 1e-12


def test_yaw_pi_maps_to_minus_pi():
    assert quaternion_to_yaw(yaw_to_quaternion(math.pi)) == -math.pi
    assert quaternion_to_yaw(Quaternion(x=0.0, y=0.0, z=1.0, w=0.0)) == -math.pi


def test_quaternion_to_yaw_ignores_scale_and_sign():
    q = yaw_to_quaternion(2.2)
    for k in (3.0, -1.0, 0.5):
        scaled = Quaternion(x=q.x * k, y=q.y * k, z=q.z * k, w=q.w * k)
        assert quaternion_to_yaw(scaled) == pytest.approx(2.2, abs=1e-12)


@pytest.mark.parametrize('yaw', YAWS)
def test_pose_stamped_round_trip(yaw):
    pose = PlanarPose(0.412, -0.137, yaw)
    msg = planar_pose_to_pose_stamped(pose, STAMP, HALF_HEIGHT)
    assert msg.header.frame_id == 'world'
    assert stamp_to_ns(msg.header.stamp) == stamp_to_ns(STAMP)
    assert msg.pose.position.z == HALF_HEIGHT
    assert_pose_close(pose_stamped_to_planar_pose(msg), pose)
    assert_pose_close(pose_stamped_to_planar_pose(cdr_round_trip(msg)), pose)


def test_pose_stamped_other_frame_and_numpy_input():
    pose = PlanarPose(np.float64(0.5), np.float32(0.25), np.float64(1.0))
    msg = planar_pose_to_pose_stamped(pose, STAMP, np.float32(0.05), frame_id='map')
    assert msg.header.frame_id == 'map'
    assert (msg.pose.position.x, msg.pose.position.y) == (0.5, 0.25)


def test_pose_decoding_does_not_validate():
    msg = planar_pose_to_pose_stamped(PlanarPose(0.0, 0.0, 0.0), STAMP, 0.0, frame_id='map')
    msg.pose.position.x = math.nan
    assert math.isnan(pose_stamped_to_planar_pose(msg).x)


# --- paths --------------------------------------------------------------------------------

def test_path_round_trip():
    plan = sample_plan()
    path = plan_to_path(plan, STAMP, HALF_HEIGHT)
    assert path.header.frame_id == 'world'
    assert len(path.poses) == plan.num_pokes + 1
    for stamped in path.poses:
        assert stamped.header.frame_id == 'world'
        assert stamp_to_ns(stamped.header.stamp) == stamp_to_ns(STAMP)
        assert stamped.pose.position.z == HALF_HEIGHT
    for decoded in (path_to_poses(path), path_to_poses(cdr_round_trip(path))):
        assert len(decoded) == len(plan.poses)
        for actual, expected in zip(decoded, plan.poses):
            assert_pose_close(actual, expected)


def test_path_headers_do_not_alias_each_other():
    path = plan_to_path(sample_plan(), STAMP, HALF_HEIGHT)
    path.poses[0].header.stamp.sec = 7
    assert path.header.stamp.sec == STAMP.sec
    assert path.poses[1].header.stamp.sec == STAMP.sec
    assert STAMP.sec == 1_700_000_000


def test_empty_path_decodes_to_nothing():
    assert path_to_poses(Path()) == ()


# --- poke sequences -----------------------------------------------------------------------

def test_poke_sequence_encoding_is_exact():
    plan = sample_plan()
    msg = plan_to_poke_sequence(plan, STAMP)
    assert msg.header.frame_id == 'world'
    assert stamp_to_ns(msg.header.stamp) == stamp_to_ns(STAMP)
    assert list(msg.joint_names) == ['striking_point', 'contact_point'] == list(POKE_JOINT_NAMES)
    assert len(msg.points) == plan.num_pokes
    for k, (point, action) in enumerate(zip(msg.points, plan.actions)):
        striking, contact = (t.translation for t in point.transforms)
        assert (striking.x, striking.y, striking.z) == (*action.striking_point, action.height)
        assert (contact.x, contact.y, contact.z) == (*action.contact_point, action.height)
        for transform in point.transforms:
            assert quaternion_to_yaw(transform.rotation) == pytest.approx(
                action.direction_yaw, abs=1e-12)
        dx, dy = action.direction
        for twist in point.velocities:
            v = twist.linear
            assert (v.x, v.y, v.z) == pytest.approx(
                (action.speed * dx, action.speed * dy, 0.0), abs=1e-12)
            assert (twist.angular.x, twist.angular.y, twist.angular.z) == (0.0, 0.0, 0.0)
        assert list(point.accelerations) == []
        assert (point.time_from_start.sec, point.time_from_start.nanosec) == (k + 1, 0)


def test_poke_sequence_round_trip():
    plan = sample_plan()
    msg = plan_to_poke_sequence(plan, STAMP)
    for decoded in (poke_sequence_to_actions(msg),
                    poke_sequence_to_actions(cdr_round_trip(msg))):
        assert len(decoded) == plan.num_pokes
        for actual, expected in zip(decoded, plan.actions):
            assert_action_close(actual, expected)


def test_poke_sequence_normalises_a_non_unit_normal():
    action = PokeAction(contact_point=(0.0, 0.0), normal=(0.0, 2.0),
                        striking_point=(0.0, 0.1), speed=0.5)
    plan = PokePlan((action,), (PlanarPose(0, 0, 0), PlanarPose(0, -0.2, 0)))
    (decoded,) = poke_sequence_to_actions(plan_to_poke_sequence(plan, STAMP))
    assert decoded.normal == pytest.approx((0.0, 1.0), abs=1e-12)
    assert decoded.speed == pytest.approx(0.5, rel=1e-12)


def test_path_and_poke_sequence_share_their_stamp():
    plan = sample_plan()
    path, sequence = plan_to_path(plan, STAMP, HALF_HEIGHT), plan_to_poke_sequence(plan, STAMP)
    assert stamp_to_ns(path.header.stamp) == stamp_to_ns(sequence.header.stamp)


def test_plan_without_pokes():
    plan = PokePlan((), (PlanarPose(0.1, 0.2, 0.3),))
    msg = plan_to_poke_sequence(plan, STAMP)
    assert list(msg.points) == []
    assert poke_sequence_to_actions(msg) == ()


def _set(obj, path, value):
    *parents, leaf = path.split('.')
    for name in parents:
        obj = obj[int(name)] if name.isdigit() else getattr(obj, name)
    setattr(obj, leaf, value)


def _map_velocities(k, fn):
    """A mutation applying fn(x, y, z) -> (x, y, z) to both velocities of point k."""
    def mutate(msg):
        for twist in msg.points[k].velocities:
            v = twist.linear
            v.x, v.y, v.z = fn(v.x, v.y, v.z)
    return mutate


def _mutated(mutate):
    msg = plan_to_poke_sequence(sample_plan(), STAMP)
    mutate(msg)
    return msg


@pytest.mark.parametrize(('mutate', 'message'), [
    (lambda m: setattr(m, 'joint_names', ['a', 'b']), r"joint_names \['a', 'b'\] are not"),
    (lambda m: setattr(m, 'joint_names', ['contact_point', 'striking_point']), 'joint_names'),
    (lambda m: setattr(m, 'joint_names', []), 'joint_names'),
    (lambda m: _set(m, 'header.frame_id', 'map'), "frame_id 'map' is not 'world'"),
    (lambda m: m.points[1].transforms.pop(), 'poke 1 has 1 transforms and 2 velocities'),
    (lambda m: m.points[0].velocities.clear(), 'poke 0 has 2 transforms and 0 velocities'),
    (lambda m: m.points[2].transforms.append(m.points[2].transforms[0]), 'poke 2 has 3'),
    (lambda m: _set(m, 'points.0.transforms.0.translation.x', math.nan),
     'poke 0 striking_point position contains NaN or inf'),
    (lambda m: _set(m, 'points.1.transforms.1.translation.z', math.inf),
     'poke 1 contact_point position contains NaN or inf'),
    (lambda m: _set(m, 'points.2.velocities.0.linear.y', -math.inf),
     'poke 2 striking_point velocity contains NaN or inf'),
    (lambda m: _set(m, 'points.0.transforms.1.rotation.w', math.nan),
     'poke 0 contact_point rotation contains NaN or inf'),
    (lambda m: _set(m, 'points.0.transforms.0.rotation', Quaternion(x=0.0, y=0.0, z=0.0, w=0.5)),
     r'poke 0 striking_point rotation quaternion is not normalised \(norm 0.5\)'),
    (lambda m: _set(m, 'points.1.transforms.0.rotation', Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)),
     'poke 1 striking_point rotation is not planar'),
    (lambda m: _set(m, 'points.1.transforms.1.rotation', yaw_to_quaternion(0.5)),
     'poke 1 striking and contact rotations differ'),
    (lambda m: _set(m, 'points.0.transforms.0.translation.z', 0.5),
     'poke 0 striking and contact heights differ'),
    (lambda m: _set(m, 'points.0.velocities.1.linear.x', 9.0),
     'poke 0 striking and contact velocities differ'),
    (_map_velocities(1, lambda x, y, z: (0.0, 0.0, 0.0)), 'poke 1 has zero speed'),
    (_map_velocities(1, lambda x, y, z: (-x, -y, -z)),
     'poke 1 velocity is not along the strike direction'),
    (_map_velocities(2, lambda x, y, z: (x, y, 0.2)),
     'poke 2 velocity is not along the strike direction'),
])
def test_malformed_poke_sequence_is_rejected(mutate, message):
    with pytest.raises(ContractError, match=message):
        poke_sequence_to_actions(_mutated(mutate))


def test_hand_written_empty_trajectory_needs_the_contract_header():
    with pytest.raises(ContractError, match='frame_id is empty'):
        poke_sequence_to_actions(MultiDOFJointTrajectory())


# --- status reports -----------------------------------------------------------------------

def test_status_diagnostic_round_trip():
    status = Status('poke_planner', 'NO_PLAN', Level.ERROR,
                    {'result': 'NO_PLAN', 'reason': 'no pose reached the goal', 'x': '1.5'})
    msg = status_to_diagnostic(status)
    assert msg.level == b'\x02'
    assert [(kv.key, kv.value) for kv in msg.values] == list(status.values.items())
    assert diagnostic_to_status(msg) == status
    assert diagnostic_to_status(cdr_round_trip(msg)) == status


@pytest.mark.parametrize('level', list(Level))
def test_every_level_round_trips(level):
    msg = status_to_diagnostic(Status('n', 'm', level))
    assert isinstance(msg.level, bytes) and msg.level == bytes([level.value])
    assert msg.level == getattr(DiagnosticStatus, level.name)
    assert diagnostic_to_status(cdr_round_trip(msg)).level is level


def test_integer_level_is_accepted():
    msg = DiagnosticStatus(name='n', message='m')
    msg.level = 1
    assert diagnostic_to_status(msg).level is Level.WARN


def test_unknown_level_is_rejected():
    with pytest.raises(ContractError, match='diagnostic level 7 is not one of OK, WARN'):
        diagnostic_to_status(DiagnosticStatus(level=b'\x07'))


def test_repeated_key_is_rejected():
    msg = DiagnosticStatus(values=[KeyValue(key='a', value='1'), KeyValue(key='a', value='2')])
    with pytest.raises(ContractError, match="'a' appears more than once"):
        diagnostic_to_status(msg)


@pytest.mark.parametrize('value', [0.1 + 0.2, 1 / 3, 1e-9 + 1e-17, 123456.789012345, 0.0,
                                   -2.5e-300, math.pi, np.float64(2.0 / 3.0)])
def test_floats_round_trip_exactly(value):
    status = planner_status(PlanResult.SUCCESS, 'ok', value, 1, 2)
    assert float_value(status, 'planning_time_s') == float(value)


def test_format_value():
    assert format_value(PlanResult.TIMEOUT) == 'TIMEOUT'
    assert format_value(np.int64(42)) == '42'
    assert format_value(np.float32(0.5)) == '0.5'
    assert format_value(math.nan) == 'nan'
    assert format_value('text') == 'text'


@pytest.mark.parametrize('result', list(PlanResult))
def test_planner_status(result):
    status = planner_status(result, 'a reason', 1.25, np.int64(4), 310, sampler='uniform')
    assert status.name == 'poke_planner'
    assert status.message == result.value
    assert status.level is (Level.OK if result is PlanResult.SUCCESS else Level.ERROR)
    assert tuple(status.values)[:len(PLANNER_STATUS_KEYS)] == PLANNER_STATUS_KEYS
    assert status.values == {'result': result.value, 'reason': 'a reason',
                             'planning_time_s': '1.25', 'num_pokes': '4', 'num_nodes': '310',
                             'sampler': 'uniform'}
    assert diagnostic_to_status(status_to_diagnostic(status)) == status


def test_planner_status_accepts_result_word():
    assert planner_status('TIMEOUT', 'r', 240, 0, 9).values['planning_time_s'] == '240.0'
    with pytest.raises(ValueError):
        planner_status('MAYBE', 'r', 0.0, 0, 0)


_EXPECTED_EXECUTOR_LEVEL = {ExecutorState.FAILED: Level.ERROR,
                            ExecutorState.CANCELED: Level.WARN}


@pytest.mark.parametrize('state', list(ExecutorState))
def test_executor_status(state):
    status = executor_status(state, 'because', 3, 1, 0.5, 12.25, 0.0125, 0.1, goal_id=7)
    assert status.name == 'poke_executor'
    assert status.message == state.value
    assert status.level is _EXPECTED_EXECUTOR_LEVEL.get(state, Level.OK)
    assert tuple(status.values)[:len(EXECUTOR_STATUS_KEYS)] == EXECUTOR_STATUS_KEYS
    assert status.values['state'] == state.value
    assert status.values['goal_id'] == '7'
    decoded = diagnostic_to_status(cdr_round_trip(status_to_diagnostic(status)))
    assert decoded == status
    assert [int_value(decoded, k) for k in ('pokes_executed', 'replans')] == [3, 1]
    assert [float_value(decoded, k) for k in EXECUTOR_STATUS_KEYS[4:]] == [0.5, 12.25, 0.0125, 0.1]


def test_unknown_errors_travel_as_nan():
    status = executor_status(ExecutorState.IDLE, 'no goal yet', 0, 0, 0.0, 0.0, math.nan,
                             math.nan)
    assert math.isnan(float_value(status, 'position_error_m'))


def test_value_parsing_errors():
    status = Status('poke_executor', 'IDLE', values={'replans': '1.5', 'reason': 'x'})
    with pytest.raises(ContractError, match="status 'poke_executor' has no value 'state'"):
        float_value(status, 'state')
    with pytest.raises(ContractError, match="'replans' = '1.5' is not an integer"):
        int_value(status, 'replans')
    with pytest.raises(ContractError, match="'reason' = 'x' is not a number"):
        float_value(status, 'reason')


def test_booleans_travel_as_true_and_false():
    status = planner_status(PlanResult.INVALID_REQUEST, 'busy', 0.0, 0, 0, busy=True)
    assert status.values['busy'] == 'true'
    decoded = diagnostic_to_status(cdr_round_trip(status_to_diagnostic(status)))
    assert bool_value(decoded, 'busy') is True
    assert bool_value(planner_status(PlanResult.SUCCESS, 'ok', 0.1, 1, 1, busy=False),
                      'busy') is False
    with pytest.raises(ContractError, match="value 'busy' = None is not 'true' or 'false'"):
        bool_value(planner_status(PlanResult.SUCCESS, 'ok', 0.1, 1, 1), 'busy')
