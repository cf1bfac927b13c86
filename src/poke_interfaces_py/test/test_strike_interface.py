"""The executor <-> arm driver seam: strike commands and strike statuses, and their errors."""
import math

import pytest

from poke_interfaces_py.conversions import (
    POKE_JOINT_NAMES, diagnostic_to_status, plan_to_poke_sequence, planner_status,
    status_to_diagnostic,
)
from poke_interfaces_py.domain import Level, PlanarPose, PlanResult, PokePlan, Status, StrikeState
from poke_interfaces_py.strike_interface import (
    StrikeRefusal, final_pose_of, msg_to_strike, refusal_of, refused_max_speed_of,
    refused_status, strike_id_of,
    strike_state_of, strike_status, strike_to_msg,
)
from poke_interfaces_py.validation import ContractError

from conversion_samples import STAMP, assert_action_close, cdr_round_trip, sample_plan

pytestmark = pytest.mark.unit


# --- strike commands --------------------------------------------------------------------------

def test_strike_round_trip():
    action = sample_plan().actions[1]
    msg = strike_to_msg(action, STAMP)
    assert len(msg.points) == 1
    assert list(msg.joint_names) == list(POKE_JOINT_NAMES)
    for decoded_msg in (msg, cdr_round_trip(msg)):
        strike_id, decoded = msg_to_strike(decoded_msg)
        assert strike_id == 1_700_000_000_123_456_789
        assert_action_close(decoded, action)


def test_strike_must_carry_exactly_one_poke():
    with pytest.raises(ContractError, match='exactly one poke, this one 3'):
        msg_to_strike(plan_to_poke_sequence(sample_plan(), STAMP))
    with pytest.raises(ContractError, match='exactly one poke, this one 0'):
        msg_to_strike(plan_to_poke_sequence(PokePlan((), (PlanarPose(0, 0, 0),)), STAMP))


def test_malformed_strike_is_rejected():
    msg = strike_to_msg(sample_plan().actions[0], STAMP)
    msg.points[0].velocities[0].linear.x = math.nan
    with pytest.raises(ContractError, match='poke 0 striking_point velocity'):
        msg_to_strike(msg)


_EXPECTED_STRIKE_LEVEL = {StrikeState.REFUSED: Level.WARN, StrikeState.FAILED: Level.ERROR}


@pytest.mark.parametrize('state', list(StrikeState))
def test_strike_status(state):
    status = strike_status(1_700_000_000_123_456_789, state, 'why', arm='panda_1')
    assert status.name == 'poke_strike'
    assert status.message == state.value
    assert status.level is _EXPECTED_STRIKE_LEVEL.get(state, Level.OK)
    assert status.values == {'strike_id': '1700000000123456789', 'state': state.value,
                             'reason': 'why', 'arm': 'panda_1'}
    decoded = diagnostic_to_status(cdr_round_trip(status_to_diagnostic(status)))
    assert strike_id_of(decoded) == 1_700_000_000_123_456_789
    assert strike_state_of(decoded) is state
    assert final_pose_of(decoded) is None


def test_done_strike_reports_final_pose():
    final = PlanarPose(0.61, -0.2, -math.pi)
    status = strike_status(5, StrikeState.DONE, '', final_pose=final)
    assert tuple(status.values) == ('strike_id', 'state', 'reason',
                                    'object_x', 'object_y', 'object_yaw')
    assert final_pose_of(diagnostic_to_status(status_to_diagnostic(status))) == final


def test_partial_or_bad_final_pose_is_rejected():
    status = strike_status(5, StrikeState.DONE, '', object_x=0.1)
    with pytest.raises(ContractError, match="no value 'object_y'"):
        final_pose_of(status)
    status = strike_status(5, StrikeState.DONE, '', final_pose=PlanarPose(math.nan, 0.0, 0.0))
    with pytest.raises(ContractError, match='final object pose contains NaN or inf'):
        final_pose_of(status)


def test_strike_status_parsing_errors():
    other = planner_status(PlanResult.SUCCESS, 'ok', 0.1, 1, 1)
    for parse in (strike_id_of, strike_state_of, final_pose_of):
        with pytest.raises(ContractError, match="'poke_planner' is not a 'poke_strike' status"):
            parse(other)
    with pytest.raises(ContractError, match="'WAITING' is not a strike state"):
        strike_state_of(Status('poke_strike', 'WAITING', values={'strike_id': '1'}))
    with pytest.raises(ContractError, match="has no value 'strike_id'"):
        strike_id_of(Status('poke_strike', 'DONE'))


def test_a_refused_status_carries_its_refusal_word():
    status = refused_status(7, StrikeRefusal.UNREACHABLE, 'unreachable: IK failed')
    decoded = diagnostic_to_status(cdr_round_trip(status_to_diagnostic(status)))
    assert strike_state_of(decoded) is StrikeState.REFUSED
    assert decoded.level is Level.WARN
    assert refusal_of(decoded) is StrikeRefusal.UNREACHABLE
    assert decoded.values['reason'] == 'unreachable: IK failed'


def test_a_joint_limits_refusal_may_say_how_fast_the_strike_could_be_made():
    status = refused_status(7, StrikeRefusal.JOINT_VELOCITY_LIMITS, 'joint velocity', 0.62)
    decoded = diagnostic_to_status(cdr_round_trip(status_to_diagnostic(status)))
    assert refused_max_speed_of(decoded) == pytest.approx(0.62)
    unsaid = refused_status(7, StrikeRefusal.UNREACHABLE, 'unreachable: IK failed')
    assert refused_max_speed_of(diagnostic_to_status(status_to_diagnostic(unsaid))) is None
    for bad in ('-0.1', 'nan', 'fast'):
        with pytest.raises(ContractError):
            refused_max_speed_of(Status('poke_strike', 'REFUSED',
                                        values={'strike_id': '1', 'max_speed': bad}))


def test_a_refusal_outside_the_vocabulary_is_a_contract_error():
    for values in ({'strike_id': '1'}, {'strike_id': '1', 'refusal': 'TIRED'}):
        with pytest.raises(ContractError, match='is not one of MALFORMED, BUSY'):
            refusal_of(Status('poke_strike', 'REFUSED', values=values))
