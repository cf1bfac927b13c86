"""Closed-loop execution of poke plans without ROS: what the executor node decides, and why.
(A push plan, the push baseline's in the table benchmark, is followed the same way.)

A `GoalRun` follows one goal from acceptance to its terminal state (SPEC §5 vocabulary,
`ExecutorState`). The node tells it what happened — a plan arrived, a poke ended with the
object observed at some pose, the planner or the arm failed, the goal was canceled — and
it answers with the next state:

- the object observed in the goal region → SUCCEEDED; checked before planning and after
  every poke, so a plan that gets there early is not executed to its end;
- the object farther than `replan_position_m` or `replan_yaw_rad` from the pose the plan
  predicted after that poke (SPEC §6: 5 cm or 10°) → REPLANNING from the observed pose;
- the plan used up without reaching the goal → REPLANNING as well;
- more than `max_replans` replans → FAILED;
- otherwise EXECUTING the next poke.
A pick-and-place plan (the baseline's one `PickPlaceAction`) is open loop: once it is
executed the goal has SUCCEEDED if the object is observed in the goal region and has FAILED
(MISSED_GOAL) otherwise, never REPLANNING.

A poke the arm refuses for its joint velocity limits, where the driver says how fast it could
be made, is sent again once at that speed less SLOWED_MARGIN if that is at least
MIN_SLOWED_FRACTION of the planned speed: re-anchored to where the object really rests, a
planned poke may need a few per cent more joint speed than the limits allow, and a
slightly slower poke beats a replan (near the reach's edge often a failed one); its
shorter slide is then checked like any other poke's. Not the plan's last poke: it decides
the goal, and slower it falls short (in S6, beyond the reach), so it is replanned from where
the object rests and resumed only if the planner finds no plan there. A resumed poke (below)
is sent at that speed however much slower it is: the planner has just found no plan from
there, so the alternative is failing (S6's last strikes, capped by joint 4 at 0.6 m/s where
0.9 was planned).

A replan that finds no plan after the object drifted off the
plan resumes the plan it left (`plan_failed`): near the edge of the arm's reach, where
drift is most likely, a new plan is often impossible while the old plan's next poke, sent
from where the object rests, still gets there; failing is never better. After a poke the
arm refused (but for a last poke it would make slower), or where no poke can move the
object, there is nothing to resume: FAILED; and a resumed poke the arm refuses (and cannot
be sent slower) fails the goal at once, since the planner has just found no plan from where
the object still rests.

Book-keeping: `pokes_executed` and `replans` count over the whole goal; the time spent in
PLANNING and REPLANNING adds up to `planning_time_s` and the time spent EXECUTING to
`execution_time_s`, so task time = planning + execution = the goal's wall time (SPEC §8).
The errors reported are those of the latest observation against the plan. Every method
takes `now` (monotonic seconds) so that tests control the clock.
"""
from __future__ import annotations

import dataclasses
import math

from poke_interfaces_py.domain import (
    Action, ExecutorState, FailureCause, PickPlaceAction, PlanarPose, PokeAction, PokePlan,
)
from poke_interfaces_py.geometry import reanchor, regrasp
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.execution.object_estimate import ObjectEstimate
from poke_planner.execution.policy import ExecutionPolicy, TrackingError
from poke_planner.execution.report import ExecutionReport

_PLANNING_STATES = (ExecutorState.PLANNING, ExecutorState.REPLANNING)
SLOWED_MARGIN = 0.05
"""A refused poke is sent again this fraction below the fastest speed the driver allows."""
MIN_SLOWED_FRACTION = 0.8
"""... if that is at least this fraction of its planned speed (a slide about a third
shorter); slower still, a replan is the better answer."""
RESUMABLE = frozenset({FailureCause.NO_PLAN})
"""The planner's failures after which the current plan may be resumed (`plan_failed`); not
TIMEOUT: the goal's time (or planning budget) is up."""


class GoalRun:
    """One goal: its state and reason, the plan being executed, counters and clocks."""

    def __init__(self, goal: GoalRegion, policy: ExecutionPolicy, now: float) -> None:
        self.goal = goal
        self.policy = policy
        self.state = ExecutorState.PLANNING
        self.reason = 'waiting for the object pose to plan from'
        self.plan: PokePlan | None = None
        self.pokes_executed = 0
        self.replans = 0
        self.planning_time_s = 0.0
        self.execution_time_s = 0.0
        self.error = TrackingError()
        self.observed: PlanarPose | None = None
        self.estimate: ObjectEstimate | None = None  # the object as learnt so far, if learnt
        self.failure: FailureCause | None = None  # why it FAILED, once it has
        self._next_poke = 0
        self._resumable = False  # replanning after a drift, with pokes of the plan left
        self._unplannable: tuple[PlanarPose, str] | None = None  # resumed from: pose, reason
        self._slowed_speed: float | None = None  # the next poke's speed, slowed after a refusal
        self._clock = now

    # --- what happened --------------------------------------------------------------------
    def observe_start(self, pose: PlanarPose, now: float) -> ExecutorState:
        """The pose the first plan starts from: SUCCEEDED if it is in the goal region already."""
        self._require(ExecutorState.PLANNING)
        self.observed = pose
        if self.goal.contains(pose):
            return self._enter(ExecutorState.SUCCEEDED, now, self._arrived('before any poke'))
        return self._enter(self.state, now, f'planning from {_pose_text(pose)}')

    def plan_ready(self, plan: PokePlan, now: float) -> ExecutorState:
        """A plan from the observed pose arrived: EXECUTING its first poke."""
        self._require(*_PLANNING_STATES)
        if plan.num_pokes == 0:
            raise ValueError('a plan to execute needs at least one poke')
        self.plan, self._next_poke, self._resumable = plan, 0, False
        self._slowed_speed = None
        return self._enter(ExecutorState.EXECUTING, now,
                           f'executing a plan of {plan.num_pokes} pokes')

    def next_action(self) -> Action:
        """The poke (or push) to send now, re-anchored to where the object really rests.

        Within the replanning thresholds the object may rest a few centimetres from the
        planned pose; the poke is defined relative to the object, so it moves with it (the
        planned striking point could otherwise lie inside the object or miss it). A
        pick-and-place grasps the object where it is observed (`regrasp`).
        """
        self._require(ExecutorState.EXECUTING)
        planned = self.plan.poses[self._next_poke]
        action = self.plan.actions[self._next_poke]
        if isinstance(action, PickPlaceAction):
            return regrasp(action, self.observed or planned)
        if self._slowed_speed is not None:
            action = dataclasses.replace(action, speed=self._slowed_speed)
        return reanchor(action, planned, self.observed or planned)

    def poke_done(self, observed: PlanarPose, now: float) -> ExecutorState:
        """The poke from `next_action` ended with the object at rest at `observed`."""
        self._require(ExecutorState.EXECUTING)
        self._next_poke += 1
        self._slowed_speed = None
        self.pokes_executed += 1
        self.observed = observed
        self.error = TrackingError.between(self.plan.poses[self._next_poke], observed)
        open_loop = isinstance(self.plan.actions[0], PickPlaceAction)
        label = 'the pick-and-place' if open_loop else \
            f'poke {self._next_poke}/{self.plan.num_pokes}'
        if self.goal.contains(observed):
            return self._enter(ExecutorState.SUCCEEDED, now, self._arrived(f'after {label}'))
        if open_loop:
            self.failure = FailureCause.MISSED_GOAL
            return self._enter(ExecutorState.FAILED, now,
                               f'{label} left the object {self.goal_distance_m:.3f} m from the '
                               f'goal, outside its {self.goal.tolerance:.3f} m tolerance (open '
                               'loop: not replanned)')
        if self.policy.off_track(self.error):
            why = (f'{label} left the object {_error_text(self.error)} from the planned pose '
                   f'(limits {self.policy.replan_position_m:.3f} m, '
                   f'{math.degrees(self.policy.replan_yaw_rad):.1f}°)')
        elif self._next_poke == self.plan.num_pokes:
            why = (f'the plan ended {self.goal_distance_m:.3f} m from the goal, outside its '
                   f'{self.goal.tolerance:.3f} m tolerance')
        elif self._next_poke == self.plan.num_pokes - 1 and self.policy.last_poke_misses(
                self.plan.poses[-2], self.plan.poses[-1], observed, self.goal):
            why = (f'{label} left the object {_error_text(self.error)} from the planned pose: '
                   f'from there the last poke would land less than '
                   f'{self.policy.last_poke_margin_m:.3f} m inside the goal region')
        else:
            return self._enter(ExecutorState.EXECUTING, now,
                               f'{label} done, {_error_text(self.error)} from the plan')
        state = self._replan(why, now)
        self._resumable = self._next_poke < self.plan.num_pokes
        return state

    def plan_failed(self, reason: str, cause: FailureCause, now: float) -> ExecutorState:
        """The planner found no plan (`cause` why, `reason` in its words):
        EXECUTING the rest of the current plan if the replan was for a drift and pokes of it
        are left, else FAILED for `cause`."""
        self._require(*_PLANNING_STATES)
        if not (self._resumable and cause in RESUMABLE):
            return self.finish(ExecutorState.FAILED, reason, now, cause)
        self._resumable = False
        self._unplannable = (self.observed, reason)
        return self._enter(ExecutorState.EXECUTING, now,
                           f'{reason}; resuming the plan at poke '
                           f'{self._next_poke + 1}/{self.plan.num_pokes}')

    def poke_refused(self, reason: str, now: float,
                     max_speed: float | None = None) -> ExecutorState:
        """The arm cannot carry out `next_action` from where the object really rests (out of
        reach, joint limits): nothing moved, so send it again slower if the driver gave the
        fastest feasible `max_speed` and that is not much slower (once; any slower for a
        resumed poke, where the planner found no plan), else plan again from the same pose.
        The plan's last poke is planned again rather than slowed, and resumed (slowed) only
        if the planner finds no plan from here."""
        self._require(ExecutorState.EXECUTING)
        planned = self.plan.actions[self._next_poke]
        stuck = self._unplannable is not None and self._unplannable[0] == self.observed
        slowable = max_speed is not None and isinstance(planned, PokeAction)
        last = self._next_poke == self.plan.num_pokes - 1
        if slowable and self._slowed_speed is None and (stuck or not last):
            slowed = (1.0 - SLOWED_MARGIN) * max_speed
            # Where the planner has just found no plan, any slower poke beats failing.
            enough = slowed > 0.0 if stuck else slowed >= MIN_SLOWED_FRACTION * planned.speed
            if enough and slowed < planned.speed:
                self._slowed_speed = slowed
                return self._enter(ExecutorState.EXECUTING, now,
                                   f'the arm refused poke {self._next_poke + 1}: {reason}: '
                                   f'sending it at {slowed:.2f} m/s instead of '
                                   f'{planned.speed:.2f} m/s')
        self._slowed_speed = None
        # A slower last poke falls short of where it was planned to land: in S6, beyond the
        # reach. The planner, from where the object really rests, plans a last poke the arm
        # can make there; only if it finds none is this one sent, as fast as the arm allows.
        self._resumable = slowable and last
        why = f'the arm refused poke {self._next_poke + 1}: {reason}'
        if stuck:
            # Nothing moved since the planner found no plan from here: it would not now.
            return self.finish(ExecutorState.FAILED, f'{why}, and from here, where the plan '
                               f'was resumed, {self._unplannable[1]}', now,
                               FailureCause.NO_PLAN)
        return self._replan(why, now)

    def _replan(self, why: str, now: float) -> ExecutorState:
        """REPLANNING from the observed pose, or FAILED once `max_replans` is used up."""
        if self.replans == self.policy.max_replans:
            self.failure = FailureCause.REPLAN_LIMIT
            return self._enter(ExecutorState.FAILED, now,
                               f'{why}, and the limit of {self.policy.max_replans} replans '
                               'is reached')
        self.replans += 1
        return self._enter(ExecutorState.REPLANNING, now,
                           f'{why}: replanning from {_pose_text(self.observed)}')

    def finish(self, state: ExecutorState, reason: str, now: float,
               cause: FailureCause = FailureCause.INTERNAL) -> ExecutorState:
        """End the goal as FAILED (for `cause`) or CANCELED with `reason` (a no-op once it has
        ended)."""
        if state not in (ExecutorState.FAILED, ExecutorState.CANCELED):
            raise ValueError(f'finish() ends a goal as FAILED or CANCELED, not {state.value}')
        if self.state.is_terminal:
            return self.state
        if state is ExecutorState.FAILED:
            self.failure = cause
        return self._enter(state, now, reason)

    # --- what to report -------------------------------------------------------------------
    @property
    def goal_distance_m(self) -> float:
        """Distance of the latest observed position from the goal position (NaN if none)."""
        if self.observed is None:
            return math.nan
        return math.dist(self.observed.position(), self.goal.position)

    def report(self, now: float) -> ExecutionReport:
        """The status values at `now`, with the time of the current state counted in."""
        self._accrue(now)
        return ExecutionReport(
            state=self.state, reason=self.reason, pokes_executed=self.pokes_executed,
            replans=self.replans, planning_time_s=self.planning_time_s,
            execution_time_s=self.execution_time_s, position_error_m=self.error.position_m,
            yaw_error_rad=self.error.yaw_rad,
            task_time_s=self.planning_time_s + self.execution_time_s,
            goal_x=self.goal.position[0], goal_y=self.goal.position[1],
            goal_tolerance_m=self.goal.tolerance, goal_distance_m=self.goal_distance_m,
            failure='' if self.failure is None else self.failure.value,
            **(self.estimate.status_values() if self.estimate is not None else {}))

    # --- internals ------------------------------------------------------------------------
    def _arrived(self, when: str) -> str:
        return (f'the object is in the goal region {when}: {self.goal_distance_m:.3f} m from '
                f'the goal, tolerance {self.goal.tolerance:.3f} m')

    def _require(self, *states: ExecutorState) -> None:
        if self.state not in states:
            raise RuntimeError(f'not possible in state {self.state.value}')

    def _accrue(self, now: float) -> None:
        """Add the time since the last call to the clock of the current state."""
        elapsed, self._clock = max(0.0, now - self._clock), now
        if self.state in _PLANNING_STATES:
            self.planning_time_s += elapsed
        elif self.state is ExecutorState.EXECUTING:
            self.execution_time_s += elapsed

    def _enter(self, state: ExecutorState, now: float, reason: str) -> ExecutorState:
        self._accrue(now)
        self.state, self.reason = state, reason
        return state


def _pose_text(pose: PlanarPose) -> str:
    return f'({pose.x:.3f}, {pose.y:.3f}, yaw {math.degrees(pose.yaw):.1f}°)'


def _error_text(error: TrackingError) -> str:
    return f'{error.position_m:.3f} m and {math.degrees(error.yaw_rad):.1f}°'
