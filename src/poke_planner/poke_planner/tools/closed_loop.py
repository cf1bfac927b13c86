"""The executor's closed loop without ROS: plan, poke the disturbed simulator, observe, replan.

What executor_node does over ROS, done with the library objects directly (one trial of the
table benchmark): `GoalRun` makes the decisions; the planner plans from the observed pose,
for the object as estimated (`ObjectEstimator.planning_model`: rounded to `model_step` of
nominal, with its spread, as the executor sets planner_node's parameters); a
`SimulatedRun` strikes as sim_bridge_node does, under the disturbance model; the estimator
learns from every executed poke. A pick-and-place plan (the baseline's) is one open-loop
action: executed once, never replanned (`GoalRun`), and not learnt from (the carried object
does not slide).

Time: task time = planning + execution as GoalRun books them, on a clock that advances by the
wall time of every plan request (first plan and replans, PokeRRT*'s models for a newly
estimated object included) and of every estimator update, and by the simulated duration of
every strike (the arm's transfer, approach, strike and lift, and the slide: at real-time
pace, as long as the hardware would take). The planning budget is over the whole goal, as
in the paper (a trial fails if no plan is found in 240 s): each request gets what is left.
The node's wall-clock timeouts have no part here; the budget and max_replans end a goal.

A push plan (the `push` baseline, which the nodes do not carry) goes through the same loop:
each push re-anchored to where the object rests, executed by `SimulatedRun.strike`, learnt
from, and replanned on drift as the executor does for pokes.
"""
from __future__ import annotations

import enum
import time
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import ExecutorState, FailureCause, PlanResult, PokeAction
from poke_interfaces_py.outcome import PokeOutcome
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.execution.goal_run import GoalRun
from poke_planner.execution.object_estimate import EstimatorSettings, ObjectEstimator
from poke_planner.execution.policy import ExecutionPolicy
from poke_planner.planning.base import Planner
from poke_planner.planning.problem import PlanningProblem, PlanningResult, Termination
from poke_planner.planning.robustness import ObjectUncertainty
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.simulated_run import SimulatedRun

PAPER_PLANNING_BUDGET_S = 240.0
"""The paper's limit: a trial fails if no plan is found within 240 s."""


class TrialFailure(str, enum.Enum):
    """Why a goal of the closed loop failed, for the tables to count by."""

    NO_PLAN_IN_TIME = 'NO_PLAN_IN_TIME'  # the planning budget ran out before a plan was found
    NO_PLAN = 'NO_PLAN'  # the planner gave up otherwise (node limit, a problem it refuses)
    OUT_OF_REACH = 'OUT_OF_REACH'  # the object rests where no poke of robot 1 can move it
    OFF_TABLE = 'OFF_TABLE'  # a strike sent the object off the table
    TIPPED = 'TIPPED'  # a strike tipped the object over
    ARM_COLLISION = 'ARM_COLLISION'  # the arm hit an obstacle or the table during a strike
    REPLAN_LIMIT = 'REPLAN_LIMIT'  # more replans were needed than max_replans allows
    MISSED_GOAL = 'MISSED_GOAL'  # an open-loop pick-and-place left the object outside the goal
    ERROR = 'ERROR'  # the trial raised (a bug, a simulator fault): its reason says what


@dataclass(frozen=True)
class LoopConfig:
    """How the loop runs: the planner's settings, the executor's policy and object model, and
    the planning budget of a goal. `estimation` None plans for the nominal object throughout
    (the executor's `estimate_object: false`), without spreads for robust_samples to draw
    from (planner_node would give it 15 %)."""

    planner: PlannerSettings
    policy: ExecutionPolicy
    estimation: EstimatorSettings | None
    model_step: float
    planning_budget_s: float = PAPER_PLANNING_BUDGET_S


@dataclass(frozen=True)
class LoopOutcome:
    """How one goal ended and what it took. Times in seconds: `planning_s` and
    `estimation_s` are wall time, `execution_s` simulated time, `task_time_s` their sum."""

    succeeded: bool
    failure: TrialFailure | None
    reason: str
    pokes: int
    replans: int
    plans: int
    task_time_s: float
    planning_s: float
    estimation_s: float
    execution_s: float
    goal_distance_m: float
    friction_estimate: float
    initial_planning_s: float = float('nan')  # wall time of the first plan request
    friction_after: tuple[float, ...] = ()  # the estimate after executed poke 1, 2, ...
    frictions_met: tuple[float, ...] = ()  # the friction the simulator gave poke 1, 2, ...


@dataclass
class _Spent:
    """What the goal has spent so far, by kind; the loop's clock is their sum."""

    planning: float = 0.0
    estimation: float = 0.0
    execution: float = 0.0

    @property
    def now(self) -> float:
        return self.planning + self.estimation + self.execution


_GOAL_RUN_FAILURES = {
    FailureCause.REPLAN_LIMIT: TrialFailure.REPLAN_LIMIT,
    FailureCause.MISSED_GOAL: TrialFailure.MISSED_GOAL,
    FailureCause.NO_PLAN: TrialFailure.NO_PLAN,  # a resumed poke refused where nothing plans
}
"""The trial's cause of a goal that `GoalRun` ended FAILED of itself, not on a plan request
or a strike fault that the loop has classified already."""


def run_goal(planner: Planner, run: SimulatedRun, goal: GoalRegion, config: LoopConfig,
             estimator: ObjectEstimator | None, seed: int) -> LoopOutcome:
    """Take the object of `run` to `goal` as executor_node would; every plan request's seed
    comes from a generator seeded with `seed`."""
    seeds = np.random.default_rng(seed)
    spent, plans, first_plan_s = _Spent(), 0, float('nan')
    friction_after: list[float] = []
    frictions_met: list[float] = []
    goal_run = GoalRun(goal, config.policy, spent.now)
    if estimator is not None:
        goal_run.estimate = estimator.reset()
    failure: TrialFailure | None = None
    state = goal_run.observe_start(run.observe(), spent.now)
    while not state.is_terminal:
        if state is ExecutorState.EXECUTING:
            start, action = goal_run.observed, goal_run.next_action()
            strike = run.strike(action)
            spent.execution += strike.outcome.sim_time
            if strike.outcome.infeasibility is not None:
                refusal = strike.outcome.infeasibility
                state = goal_run.poke_refused(refusal.reason, spent.now, refusal.max_speed)
            elif strike.outcome.fault is not None:
                failure = strike_failure(strike.outcome)
                state = goal_run.finish(ExecutorState.FAILED, f'the strike of poke '
                                        f'{goal_run.pokes_executed + 1} failed: '
                                        f'{strike.outcome.fault}', spent.now,
                                        FailureCause.STRIKE)
            else:
                if estimator is not None and isinstance(action, PokeAction):
                    began = time.perf_counter()
                    goal_run.estimate = estimator.update(start, action, strike.observed)
                    spent.estimation += time.perf_counter() - began
                    friction_after.append(goal_run.estimate.friction)
                    frictions_met.append(strike.friction)
                state = goal_run.poke_done(strike.observed, spent.now)
        else:
            left = config.planning_budget_s - spent.planning
            if left <= 0.0:
                failure = TrialFailure.NO_PLAN_IN_TIME
                state = goal_run.finish(ExecutorState.FAILED, 'the planning budget of '
                                        f'{config.planning_budget_s:g} s is used up',
                                        spent.now, FailureCause.TIMEOUT)
                continue
            began = time.perf_counter()
            result = _plan(planner, goal_run, estimator, config, left,
                           int(seeds.integers(2**31)))
            spent.planning += time.perf_counter() - began
            if plans == 0:
                first_plan_s = spent.planning
            plans += 1
            if result.succeeded:
                state = goal_run.plan_ready(result.plan, spent.now)
            else:
                cause_of_trial, cause = planning_failure(result)
                state = goal_run.plan_failed(result.reason, cause, spent.now)
                if state is ExecutorState.FAILED:
                    failure = cause_of_trial
    if state is ExecutorState.FAILED and failure is None:
        failure = _GOAL_RUN_FAILURES[goal_run.failure]
    report = goal_run.report(spent.now)
    return LoopOutcome(
        succeeded=state is ExecutorState.SUCCEEDED, failure=failure, reason=report.reason,
        pokes=report.pokes_executed, replans=report.replans, plans=plans,
        task_time_s=report.task_time_s, planning_s=spent.planning,
        estimation_s=spent.estimation, execution_s=spent.execution,
        goal_distance_m=report.goal_distance_m, friction_estimate=report.friction_estimate,
        initial_planning_s=first_plan_s, friction_after=tuple(friction_after),
        frictions_met=tuple(frictions_met))


def _plan(planner: Planner, goal_run: GoalRun, estimator: ObjectEstimator | None,
          config: LoopConfig, budget_s: float, seed: int) -> PlanningResult:
    """One plan request from the observed pose, for the object as estimated so far."""
    if estimator is not None:
        model = estimator.planning_model(config.model_step)
        planner.set_object_dynamics(model['object_friction'], model['object_mass'],
                                    ObjectUncertainty(model['object_friction_std'],
                                                      model['object_mass_std']))
    problem = PlanningProblem(planner.scenario, goal_run.observed, goal_run.goal)
    return planner.solve(problem, Termination(budget_s, planner.settings.max_nodes), seed)


def planning_failure(result: PlanningResult) -> tuple[TrialFailure, FailureCause]:
    """Why a plan request without a plan ends the goal: the trial's cause and the
    executor's."""
    if result.unmovable:
        return TrialFailure.OUT_OF_REACH, FailureCause.OUT_OF_REACH
    if result.status is PlanResult.TIMEOUT:
        return TrialFailure.NO_PLAN_IN_TIME, FailureCause.TIMEOUT
    return TrialFailure.NO_PLAN, FailureCause.NO_PLAN


def strike_failure(outcome: PokeOutcome) -> TrialFailure:
    """Which fault of an executed strike ended the goal (the object lost comes first)."""
    if outcome.off_table:
        return TrialFailure.OFF_TABLE
    if outcome.tipped:
        return TrialFailure.TIPPED
    return TrialFailure.ARM_COLLISION
