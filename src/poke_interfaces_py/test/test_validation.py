"""Validation of incoming poses and tolerances: each error case gives its clear sentence."""
import math

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Quaternion

from poke_interfaces_py.conversions import planar_pose_to_pose_stamped, yaw_to_quaternion
from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.validation import (
    ContractError, check_frame, check_planar_orientation, validate_pose_stamped,
    validate_tolerance,
)

pytestmark = pytest.mark.unit


def _pose_msg(x=0.4, y=-0.1, yaw=1.0, frame_id='world') -> PoseStamped:
    return planar_pose_to_pose_stamped(PlanarPose(x, y, yaw), Time(sec=3), 0.025, frame_id)


def _rpy_quaternion(roll, pitch, yaw) -> Quaternion:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return Quaternion(x=sr * cp * cy - cr * sp * sy, y=cr * sp * cy + sr * cp * sy,
                      z=cr * cp * sy - sr * sp * cy, w=cr * cp * cy + sr * sp * sy)


def test_contract_error_is_a_value_error():
    assert issubclass(ContractError, ValueError)


@pytest.mark.parametrize('yaw', [0.0, 1.0, -2.5, math.pi - 1e-9, -math.pi])
def test_valid_pose_gives_planar_pose(yaw):
    pose = validate_pose_stamped(_pose_msg(yaw=yaw))
    assert (pose.x, pose.y) == (0.4, -0.1)
    assert pose.yaw_error_to(PlanarPose(0, 0, yaw)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize('axis', ['x', 'y', 'z'])
@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_non_finite_position(axis, bad):
    msg = _pose_msg()
    setattr(msg.pose.position, axis, bad)
    with pytest.raises(ContractError, match='^position contains NaN or inf$'):
        validate_pose_stamped(msg)


@pytest.mark.parametrize('axis', ['x', 'y', 'z', 'w'])
def test_non_finite_orientation(axis):
    msg = _pose_msg()
    setattr(msg.pose.orientation, axis, math.nan)
    with pytest.raises(ContractError, match='^orientation contains NaN or inf$'):
        validate_pose_stamped(msg)


def test_unnormalised_quaternion_reports_norm():
    msg = _pose_msg(yaw=0.0)
    msg.pose.orientation.w = 0.87
    with pytest.raises(ContractError) as error:
        validate_pose_stamped(msg)
    assert str(error.value) == 'orientation quaternion is not normalised (norm 0.87)'


def test_zero_quaternion_is_not_normalised():
    msg = _pose_msg()
    msg.pose.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
    with pytest.raises(ContractError, match=r'not normalised \(norm 0\)'):
        validate_pose_stamped(msg)


def test_slightly_unnormalised_quaternion_is_accepted():
    msg = _pose_msg(yaw=0.7)
    q = msg.pose.orientation
    q.z, q.w = q.z * 1.0009, q.w * 1.0009
    assert validate_pose_stamped(msg).yaw == pytest.approx(0.7, abs=1e-12)


@pytest.mark.parametrize(('roll', 'pitch'), [(0.01, 0.0), (0.0, -0.01), (math.pi, 0.0),
                                             (0.0, math.pi / 2)])
def test_tilted_orientation_is_not_planar(roll, pitch):
    msg = _pose_msg()
    msg.pose.orientation = _rpy_quaternion(roll, pitch, 0.3)
    with pytest.raises(ContractError, match='^orientation is not planar'):
        validate_pose_stamped(msg)


def test_tiny_tilt_is_accepted():
    msg = _pose_msg()
    msg.pose.orientation = _rpy_quaternion(5e-4, -5e-4, 0.3)
    assert validate_pose_stamped(msg).yaw == pytest.approx(0.3, abs=1e-6)


def test_negated_quaternion_is_the_same_rotation():
    q = yaw_to_quaternion(2.0)
    negated = Quaternion(x=-q.x, y=-q.y, z=-q.z, w=-q.w)
    assert check_planar_orientation(negated) == pytest.approx(2.0, abs=1e-12)


def test_wrong_frame():
    with pytest.raises(ContractError) as error:
        validate_pose_stamped(_pose_msg(frame_id='map'))
    assert str(error.value) == "frame_id 'map' is not 'world'"


def test_other_expected_frame():
    assert validate_pose_stamped(_pose_msg(frame_id='map'), expected_frame='map').x == 0.4
    with pytest.raises(ContractError, match="frame_id 'world' is not 'map'"):
        validate_pose_stamped(_pose_msg(), expected_frame='map')


def test_empty_frame_rejected_unless_allowed():
    msg = _pose_msg(frame_id='')
    with pytest.raises(ContractError, match="^frame_id is empty; expected 'world'$"):
        validate_pose_stamped(msg)
    assert validate_pose_stamped(msg, allow_empty_frame=True).y == -0.1


def test_allowed_empty_frame_still_checks_numbers():
    msg = _pose_msg(frame_id='')
    msg.pose.position.x = math.nan
    with pytest.raises(ContractError, match='position'):
        validate_pose_stamped(msg, allow_empty_frame=True)


def test_check_frame_allows_only_expected():
    check_frame('world')
    check_frame('', allow_empty=True)
    with pytest.raises(ContractError):
        check_frame('World')


def test_labelled_orientation_errors_name_their_subject():
    with pytest.raises(ContractError, match='^poke 2 rotation quaternion is not normalised'):
        check_planar_orientation(Quaternion(w=2.0), 'poke 2 rotation')


@pytest.mark.parametrize(('value', 'default', 'expected'), [
    (0.05, None, 0.05),
    (0.05, 0.02, 0.05),
    (0.0, 0.02, 0.02),
    (-1.0, 0.02, 0.02),
    (0.0, None, None),
])
def test_tolerance(value, default, expected):
    assert validate_tolerance(value, default) == expected


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_non_finite_tolerance_is_an_error(bad):
    with pytest.raises(ContractError, match='tolerance .* is not a finite number'):
        validate_tolerance(bad, 0.02)
