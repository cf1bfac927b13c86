"""The executor's decisions (poke_planner.execution.goal_run), driven with a hand-made plan and clock."""
import math

import pytest

from poke_interfaces_py.domain import (
    ExecutorState, FailureCause, PickPlaceAction, PlanarPose, PokeAction, PokePlan, PushAction,
)
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.geometry import reanchor
from poke_planner.execution.goal_run import GoalRun
from poke_planner.execution.policy import ExecutionPolicy, TrackingError
from poke_planner.execution.report import ExecutionReport

pytestmark = pytest.mark.unit

GOAL = GoalRegion((0.80, 0.10), 0.05)
START = PlanarPose(0.40, -0.05, 0.0)
MIDDLE = PlanarPose(0.60, 0.02, 0.2)
END = PlanarPose(0.79, 0.09, 0.3)
PLAN = PokePlan(
    actions=tuple(PokeAction(contact_point=(x, 0.0), normal=(-1.0, 0.0),
                             striking_point=(x - 0.03, 0.0), speed=0.5, height=0.025)
                  for x in (0.355, 0.555)),
    poses=(START, MIDDLE, END))


def near(pose: PlanarPose, dx: float = 0.0, dyaw_deg: float = 0.0) -> PlanarPose:
    return PlanarPose(pose.x + dx, pose.y, pose.yaw + math.radians(dyaw_deg))


def executing(policy: ExecutionPolicy = ExecutionPolicy()) -> GoalRun:
    """A run that planned from START for 2 s (t = 0..2) and is executing PLAN."""
    run = GoalRun(GOAL, policy, now=0.0)
    assert run.observe_start(START, now=0.5) is ExecutorState.PLANNING
    assert run.plan_ready(PLAN, now=2.0) is ExecutorState.EXECUTING
    return run


def test_a_run_on_track_succeeds_with_its_counters_and_clocks():
    run = executing()
    assert run.next_action() == PLAN.actions[0]
    assert run.poke_done(near(MIDDLE, dx=0.01), now=3.0) is ExecutorState.EXECUTING
    # The object rests 1 cm beyond the planned pose: the next poke moves with it.
    shifted = run.next_action()
    assert shifted.contact_point[0] == pytest.approx(PLAN.actions[1].contact_point[0] + 0.01)
    assert shifted.striking_point[0] == pytest.approx(PLAN.actions[1].striking_point[0] + 0.01)
    assert shifted.normal == pytest.approx(PLAN.actions[1].normal)
    assert shifted.speed == PLAN.actions[1].speed
    assert run.error.position_m == pytest.approx(0.01)
    assert run.poke_done(END, now=4.5) is ExecutorState.SUCCEEDED
    report = run.report(now=9.0)  # time after the end counts nowhere
    assert report.state is ExecutorState.SUCCEEDED
    assert (report.pokes_executed, report.replans) == (2, 0)
    assert report.planning_time_s == pytest.approx(2.0)
    assert report.execution_time_s == pytest.approx(2.5)
    assert report.task_time_s == pytest.approx(4.5)
    assert report.goal_distance_m == pytest.approx(math.hypot(0.01, 0.01))
    assert (report.goal_x, report.goal_y, report.goal_tolerance_m) == (0.80, 0.10, 0.05)
    assert 'goal region after poke 2/2' in report.reason


def test_the_goal_region_ends_the_run_mid_plan_even_off_track():
    run = executing()
    assert run.poke_done(PlanarPose(0.82, 0.12, 2.0), now=3.0) is ExecutorState.SUCCEEDED
    assert run.pokes_executed == 1 and run.replans == 0


def test_an_object_already_in_the_goal_region_needs_no_plan():
    run = GoalRun(GOAL, ExecutionPolicy(), now=0.0)
    assert run.observe_start(PlanarPose(0.81, 0.11, 1.0), now=0.25) is ExecutorState.SUCCEEDED
    assert 'before any poke' in run.reason
    assert run.report(now=1.0).planning_time_s == pytest.approx(0.25)


@pytest.mark.parametrize('observed, what', [
    (near(MIDDLE, dx=0.051), '0.051 m'),         # position just beyond 5 cm
    (near(MIDDLE, dyaw_deg=10.5), '10.5°'),      # yaw just beyond 10°
])
def test_an_observation_beyond_either_limit_replans_from_it(observed, what):
    run = executing()
    assert run.poke_done(observed, now=3.0) is ExecutorState.REPLANNING
    assert run.replans == 1 and run.pokes_executed == 1
    assert what in run.reason and 'replanning from (' in run.reason
    with pytest.raises(RuntimeError):
        run.next_action()
    assert run.plan_ready(PLAN, now=4.0) is ExecutorState.EXECUTING
    # The new plan starts at its first poke, anchored to the pose it was replanned from.
    assert run.next_action() == reanchor(PLAN.actions[0], PLAN.poses[0], observed)
    report = run.report(now=4.0)
    assert report.planning_time_s == pytest.approx(3.0)  # initial 2 s + replanning 1 s
    assert report.execution_time_s == pytest.approx(1.0)


def test_errors_within_the_limits_keep_executing():
    run = executing()
    assert run.poke_done(near(MIDDLE, dx=0.049, dyaw_deg=9.5), now=3.0) is \
        ExecutorState.EXECUTING


def test_a_last_poke_predicted_to_land_near_the_goals_edge_is_replanned_first():
    """END lies 1.4 cm from the goal's centre; the object's offset after poke 1 moves where
    the last poke lands."""
    margin = ExecutionPolicy(last_poke_margin_m=0.01)
    run = executing(margin)
    # 4.5 cm short of MIDDLE (within the replan limits): the landing moves 4.5 cm too, to
    # 5.6 cm from the goal's centre.
    assert run.poke_done(near(MIDDLE, dx=-0.045), now=3.0) is ExecutorState.REPLANNING
    assert 'the last poke would land less than 0.010 m inside the goal region' in run.reason
    # 4 cm beyond it: the landing, 3.2 cm from the centre, is 1.8 cm inside the region.
    assert executing(margin).poke_done(near(MIDDLE, dx=0.04), now=3.0) is \
        ExecutorState.EXECUTING
    # Without a margin the last poke goes out whatever the offset.
    assert executing().poke_done(near(MIDDLE, dx=-0.045), now=3.0) is ExecutorState.EXECUTING


def test_a_plan_used_up_outside_the_goal_replans():
    run = executing()
    run.poke_done(MIDDLE, now=3.0)
    outside = PlanarPose(0.765, 0.055, 0.3)  # 5.7 cm from the goal, 4.3 cm from END
    assert run.poke_done(outside, now=4.0) is ExecutorState.REPLANNING
    assert 'the plan ended 0.057 m from the goal' in run.reason


def test_the_replan_limit_fails_the_run():
    run = executing(ExecutionPolicy(max_replans=1))
    assert run.poke_done(near(MIDDLE, dx=0.2), now=3.0) is ExecutorState.REPLANNING
    run.plan_ready(PLAN, now=4.0)
    assert run.poke_done(near(MIDDLE, dx=0.2), now=5.0) is ExecutorState.FAILED
    assert run.replans == 1 and 'limit of 1 replans' in run.reason
    assert run.report(now=5.0).failure == FailureCause.REPLAN_LIMIT.value


def test_finish_ends_a_run_once_and_only_as_failed_or_canceled():
    run = executing()
    assert run.finish(ExecutorState.CANCELED, 'preempted by a new goal', now=3.0) is \
        ExecutorState.CANCELED
    assert run.finish(ExecutorState.FAILED, 'later', now=4.0) is ExecutorState.CANCELED
    assert run.reason == 'preempted by a new goal'
    assert run.report(now=5.0).execution_time_s == pytest.approx(1.0)
    assert run.report(now=5.0).failure == ''
    failed = executing()
    failed.finish(ExecutorState.FAILED, 'the planner found no plan', 3.0, FailureCause.NO_PLAN)
    assert failed.report(now=3.0).failure == 'NO_PLAN'
    with pytest.raises(ValueError):
        executing().finish(ExecutorState.SUCCEEDED, 'no', now=3.0)


def test_misuse_is_refused():
    run = GoalRun(GOAL, ExecutionPolicy(), now=0.0)
    with pytest.raises(RuntimeError):
        run.poke_done(START, now=1.0)
    with pytest.raises(ValueError, match='at least one poke'):
        run.plan_ready(PokePlan(actions=(), poses=(START,)), now=1.0)


@pytest.mark.parametrize('kwargs', [{'replan_position_m': 0.0}, {'replan_yaw_rad': math.nan},
                                    {'max_replans': -1}, {'last_poke_margin_m': -0.01}])
def test_policy_rejects_unusable_limits(kwargs):
    with pytest.raises(ValueError):
        ExecutionPolicy(**kwargs)


def test_defaults_are_the_journal_thresholds_and_an_idle_report():
    policy = ExecutionPolicy()
    assert policy.replan_position_m == 0.05
    assert math.degrees(policy.replan_yaw_rad) == pytest.approx(10.0)
    idle = ExecutionReport()
    assert idle.state is ExecutorState.IDLE and math.isnan(idle.position_error_m)
    assert math.isnan(TrackingError().yaw_rad)
    assert TrackingError.between(PlanarPose(0, 0, 3.1), PlanarPose(0, 0, -3.1)).yaw_rad == \
        pytest.approx(2 * math.pi - 6.2)


def test_a_replan_without_a_plan_after_a_drift_resumes_the_plan():
    """Near the edge of the reach a new plan may not exist where the old plan's next poke,
    sent from where the object rests, still gets there."""
    run = executing()
    drifted = near(MIDDLE, dyaw_deg=12.0)
    assert run.poke_done(drifted, now=3.0) is ExecutorState.REPLANNING
    assert run.plan_failed('no plan: every node of the tree failed to extend',
                           FailureCause.NO_PLAN, now=4.0) is ExecutorState.EXECUTING
    assert 'resuming the plan at poke 2/2' in run.reason
    assert run.next_action() == reanchor(PLAN.actions[1], MIDDLE, drifted)
    assert run.poke_done(END, now=5.0) is ExecutorState.SUCCEEDED
    assert run.report(now=5.0).planning_time_s == pytest.approx(3.0)  # 2 s + 1 s replanning


@pytest.mark.parametrize('how, cause', [
    ('refused', FailureCause.NO_PLAN),    # the refused poke would be refused again
    ('used up', FailureCause.NO_PLAN),    # no poke of the plan is left
    ('drift', FailureCause.OUT_OF_REACH),  # no poke can move the object
    ('drift', FailureCause.TIMEOUT),      # the goal's time is up
])
def test_a_replan_without_a_plan_fails_when_nothing_can_be_resumed(how, cause):
    run = executing()
    if how == 'refused':
        run.poke_refused('joint velocity limits exceeded', now=2.5)
    elif how == 'used up':
        run.poke_done(MIDDLE, now=3.0)
        assert run.poke_done(PlanarPose(0.765, 0.055, 0.3), now=4.0) is ExecutorState.REPLANNING
    else:
        run.poke_done(near(MIDDLE, dx=0.2), now=3.0)
    assert run.plan_failed('the planner found no plan', cause, now=4.5) is ExecutorState.FAILED
    assert run.report(now=4.5).failure == cause.value
    assert run.reason == 'the planner found no plan'


def test_a_resumed_poke_the_arm_refuses_fails_at_once():
    """Nothing moved since the planner found no plan from there: no replan is asked for."""
    run = executing()
    run.poke_done(near(MIDDLE, dx=0.2), now=3.0)
    run.plan_failed('no plan: every node of the tree failed to extend', FailureCause.NO_PLAN,
                    now=4.0)
    assert run.poke_refused('unreachable: striking point is out of reach', now=4.5) is \
        ExecutorState.FAILED
    assert run.report(now=4.5).failure == FailureCause.NO_PLAN.value
    assert run.reason == ('the arm refused poke 2: unreachable: striking point is out of '
                          'reach, and from here, where the plan was resumed, no plan: every '
                          'node of the tree failed to extend')
    assert run.replans == 1


def test_a_resumed_plan_is_resumed_once():
    run = executing()
    run.poke_done(near(MIDDLE, dx=0.2), now=3.0)
    run.plan_failed('no plan', FailureCause.NO_PLAN, now=4.0)
    # The resumed poke drifts off the plan again: a replan, and no second resume.
    assert run.poke_done(near(END, dx=0.2), now=4.5) is ExecutorState.REPLANNING
    assert run.plan_failed('no plan', FailureCause.NO_PLAN, now=5.0) is ExecutorState.FAILED


def test_a_resumed_poke_refused_for_its_joint_speeds_goes_however_much_slower_once():
    """Failing is the alternative (S6's last strikes: 0.6 m/s where 0.9 was planned)."""
    run = executing()
    run.poke_done(near(MIDDLE, dx=0.2), now=3.0)
    run.plan_failed('no plan', FailureCause.NO_PLAN, now=4.0)
    planned = PLAN.actions[1].speed
    max_speed = 0.5 * planned  # far below MIN_SLOWED_FRACTION of it
    assert run.poke_refused('joint velocity limits exceeded', now=4.5, max_speed=max_speed) \
        is ExecutorState.EXECUTING
    assert run.next_action().speed == pytest.approx(0.95 * max_speed)
    # Refused again: nothing moved and nothing plans from here.
    assert run.poke_refused('joint velocity limits exceeded', now=5.0,
                            max_speed=0.5 * max_speed) is ExecutorState.FAILED
    assert run.report(now=5.0).failure == FailureCause.NO_PLAN.value


def test_a_refused_poke_replans_from_the_same_pose_until_the_limit():
    run = executing(ExecutionPolicy(max_replans=1))
    assert run.poke_refused('unreachable: striking point is out of reach', now=2.5) \
        is ExecutorState.REPLANNING
    assert run.replans == 1 and run.pokes_executed == 0
    assert 'refused poke 1' in run.reason and 'replanning from (' in run.reason
    assert run.plan_ready(PLAN, now=3.0) is ExecutorState.EXECUTING
    assert run.poke_refused('joint velocity limits exceeded', now=3.5) is ExecutorState.FAILED
    assert 'limit of 1 replans' in run.reason


def test_a_poke_refused_for_its_joint_speeds_goes_again_a_little_slower_once():
    run = executing()
    planned = PLAN.actions[0].speed  # 0.5 m/s
    assert run.poke_refused('joint velocity limits exceeded', now=2.5, max_speed=0.45) \
        is ExecutorState.EXECUTING
    assert run.replans == 0 and 'sending it at 0.43 m/s instead of 0.50 m/s' in run.reason
    slowed = run.next_action()
    assert slowed.speed == pytest.approx(0.95 * 0.45)
    assert slowed.contact_point == PLAN.actions[0].contact_point
    # Refused again: replanned, not slowed once more.
    assert run.poke_refused('joint velocity limits exceeded', now=3.0, max_speed=0.4) \
        is ExecutorState.REPLANNING
    # The next poke goes at its own planned speed.
    run = executing()
    run.poke_refused('joint velocity limits exceeded', now=2.5, max_speed=0.45)
    run.poke_done(MIDDLE, now=3.0)
    assert run.next_action().speed == PLAN.actions[1].speed == planned


def test_a_last_poke_refused_for_its_joint_speeds_is_replanned_and_only_then_slowed():
    """Slower, the poke that decides the goal falls short (S6: beyond the reach)."""
    run = executing()
    run.poke_done(MIDDLE, now=3.0)
    planned = PLAN.actions[1].speed
    assert run.poke_refused('joint velocity limits exceeded', now=3.5,
                            max_speed=0.9 * planned) is ExecutorState.REPLANNING
    assert run.replans == 1 and 'refused poke 2' in run.reason
    # No plan from here: the last poke is resumed, and goes as fast as the arm allows.
    assert run.plan_failed('no plan', FailureCause.NO_PLAN, now=4.0) is ExecutorState.EXECUTING
    assert run.next_action().speed == planned
    assert run.poke_refused('joint velocity limits exceeded', now=4.5,
                            max_speed=0.9 * planned) is ExecutorState.EXECUTING
    assert run.next_action().speed == pytest.approx(0.95 * 0.9 * planned)
    assert run.poke_done(END, now=5.0) is ExecutorState.SUCCEEDED


@pytest.mark.parametrize('max_speed', [None, 0.39])  # no speed given; 0.37 m/s < 80 % of 0.5
def test_a_refused_poke_that_cannot_go_nearly_as_fast_is_replanned(max_speed):
    run = executing()
    assert run.poke_refused('joint velocity limits exceeded', now=2.5, max_speed=max_speed) \
        is ExecutorState.REPLANNING


PICK_PLACE = PokePlan(actions=(PickPlaceAction(START, math.pi / 2.0, END, 0.1),),
                      poses=(START, END))


def picking_and_placing() -> GoalRun:
    """A run that planned from START for 2 s and is executing the pick-and-place plan."""
    run = GoalRun(GOAL, ExecutionPolicy(), now=0.0)
    run.observe_start(near(START, dx=0.004, dyaw_deg=2.0), now=0.5)
    assert run.plan_ready(PICK_PLACE, now=2.0) is ExecutorState.EXECUTING
    return run


def test_a_pick_and_place_grasps_the_object_where_it_is_observed():
    action = picking_and_placing().next_action()
    assert action.grasp_pose == near(START, dx=0.004, dyaw_deg=2.0)
    assert action.grasp_yaw == pytest.approx(math.pi / 2.0 + math.radians(2.0))
    assert action.place_pose == END


def test_a_pick_and_place_into_the_goal_region_succeeds():
    run = picking_and_placing()
    assert run.poke_done(near(END, dx=0.01), now=8.0) is ExecutorState.SUCCEEDED
    assert 'after the pick-and-place' in run.reason
    assert (run.pokes_executed, run.replans) == (1, 0)


def test_a_pick_and_place_that_misses_the_goal_fails_instead_of_replanning():
    run = picking_and_placing()
    assert run.poke_done(PlanarPose(0.70, 0.10, 0.0), now=8.0) is ExecutorState.FAILED
    assert run.failure is FailureCause.MISSED_GOAL and run.replans == 0
    assert 'open loop' in run.reason and '0.100 m from the goal' in run.reason


def test_a_push_plan_is_followed_like_a_poke_plan_its_pushes_moving_with_the_object():
    pushes = tuple(PushAction(contact_point=(x, 0.0), direction=(1.0, 0.0),
                              approach_point=(x - 0.03, 0.0), distance=0.12, speed=0.05,
                              height=0.025) for x in (0.355, 0.555))
    run = GoalRun(GOAL, ExecutionPolicy(), now=0.0)
    run.observe_start(START, now=0.0)
    assert run.plan_ready(PokePlan(pushes, (START, MIDDLE, END)), now=1.0) is \
        ExecutorState.EXECUTING
    turned = near(MIDDLE, dx=0.01, dyaw_deg=5.0)  # within the limits
    assert run.poke_done(turned, now=5.0) is ExecutorState.EXECUTING
    shifted = run.next_action()
    assert shifted == reanchor(pushes[1], MIDDLE, turned)
    assert isinstance(shifted, PushAction)
    assert shifted.distance == 0.12 and shifted.speed == 0.05
    assert math.atan2(shifted.direction[1], shifted.direction[0]) == \
        pytest.approx(math.radians(5.0))
    assert math.dist(shifted.approach_point, shifted.contact_point) == pytest.approx(0.03)
    assert run.poke_done(near(END, dx=0.06), now=9.0) is ExecutorState.REPLANNING  # drifted
