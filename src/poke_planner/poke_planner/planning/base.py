"""The interface every planner implements, and the problem checks they all share.

A planner is built for one scenario (it builds and owns that scenario's propagator, which is
costly to create) and answers `solve(problem)` with a `PlanningResult`. New planners (push,
pick-and-place, a faster poke model) are new subclasses, registered by name in
`poke_planner.planning` (the registry, above every planner: this module names none).
"""
from __future__ import annotations

import abc
import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PlanResult
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.problem import (
    CutShort, PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.robustness import (
    ObjectSamples, ObjectUncertainty, OutcomeCheck, learnt,
)
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tunnel_traps import TunnelTraps
from poke_planner.planning.validity import PoseValidity


START_CONTACT_TOLERANCE = 0.01  # m of footprint overlap accepted at the start (contact)
SAMPLES_STREAM = 1  # the object samples' generator: seeded by (seed, this), apart from the
# search's, so that the search with robust_samples = 0 is unchanged


class Planner(abc.ABC):
    """Base class: validates the problem, runs `_solve`, fills in the planning time."""

    name = ''
    plans_pokes = True
    """Whether its plans are pokes only: the ROS nodes carry nothing else (PokeAction
    messages), so planner_node refuses a planner that plans otherwise (the pick-and-place and
    push baselines), which the table benchmark runs."""
    action_name = 'poke'
    """What its actions are called in reasons."""

    @classmethod
    def unavailable(cls) -> str | None:
        """Why this planner cannot be built here (an optional package it needs is not
        installed), or None: it can."""
        return None

    def __init__(self, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> None:
        self.scenario = scenario
        self.settings = settings
        self.propagators = propagators
        self.rollouts = Rollouts(propagators, scenario, settings.rollout_workers)
        self.uncertainty = ObjectUncertainty()
        # Each request gets its own (`solve`); until the first, the nominal checks.
        self.outcome_check = OutcomeCheck(self.rollouts, scenario.goal, [], [],
                                          settings.robust_fraction, (0.0, 0.0), math.inf)
        self.validity = PoseValidity(scenario, settings.obstacle_clearance)
        # A start is where the object really rests: it may touch an obstacle it grazed, so
        # only overlaps deeper than the contact tolerance make it invalid.
        self.start_validity = PoseValidity(scenario, -START_CONTACT_TOLERANCE)
        # The poses under a lintel from which this planner's actions cannot move the object
        # (a node there is a dead end), or None: a planner that does not know.
        self.traps: TunnelTraps | None = None

    @property
    def reach(self) -> float:
        """Farthest object centre (m from robot 1's base) with a contour point within arm_reach."""
        size = self.scenario.object.size
        return self.settings.arm_reach + math.hypot(size[0], size[1]) / 2.0

    def prepare(self) -> None:
        """Build now what requests would otherwise build on first use (rollout workers,
        models), so that the first request is as quick as the others."""
        self.rollouts.wait_ready()

    def set_object_dynamics(self, friction: float, mass: float,
                            uncertainty: ObjectUncertainty = ObjectUncertainty()) -> None:
        """Plan for an object with this friction and mass from the next request on (the
        executor's estimate of the real one), and check the decisive pokes under samples of
        `uncertainty` (`robust_samples`); models built for another object are dropped."""
        self.uncertainty = uncertainty
        previous = (self.scenario.object.friction, self.scenario.object.mass)
        if previous == (friction, mass):
            return
        self.scenario = self.scenario.with_object_dynamics(friction, mass)
        self.rollouts.set_object_dynamics(friction, mass)
        self.object_changed(previous)

    def object_changed(self, previous: tuple[float, float]) -> None:
        """Put away what was built for the `previous` (friction, mass). Nothing, unless a
        planner has models."""

    def close(self) -> None:
        """Release the planner's propagators (and rollout workers)."""
        self.rollouts.close()

    def solve(self, problem: PlanningProblem, termination: Termination | None = None,
              seed: int | None = None) -> PlanningResult:
        """Plan for `problem`; every random choice comes from a generator seeded with `seed`."""
        termination = termination or Termination(self.settings.time_budget_s, self.settings.max_nodes)
        rejection = self.check_problem(problem)
        if rejection is not None:
            status, reason = rejection
            return PlanningResult(status, reason, stats=PlanningStats(termination.elapsed()),
                                  unmovable=self.out_of_reach(problem.start))
        seed = self.settings.seed if seed is None else seed
        if self.traps is not None and self.traps.traps(problem.start) \
                and not problem.goal.contains(problem.start):
            return PlanningResult(
                PlanResult.NO_PLAN,
                f'no plan: no poke of robot 1 moves the object at ({problem.start.x:.3f}, '
                f'{problem.start.y:.3f}): it rests under a tunnel\'s lintel, where every '
                f'{self.action_name} around it is infeasible or sweeps the arm into the divider',
                stats=PlanningStats(termination.elapsed()), unmovable=True)
        samples = ObjectSamples.draw(self.settings.robust_samples,
                                     np.random.default_rng([seed, SAMPLES_STREAM]))
        robust = self.outcome_check = self._outcome_check(problem, samples)
        # The robust search gets robust_time_s: from some starts its time has a heavy tail
        # (S6 from starts within 3 mm of each other: 3 to 20 s, or over 60 s; 1 to 7 s
        # nominally), and a nominal plan in time beats no plan.
        searching = termination if robust.is_nominal else \
            CutShort(termination, self.settings.robust_time_s)
        result = self._solve(problem, searching, np.random.default_rng(seed))
        if result.plan is None and not robust.is_nominal and not result.unmovable \
                and not termination.out_of_time():
            # No plan holds under the samples (near the edge of the reach, say) or none was
            # found in robust_time_s, and the robust search's tree held no poke landing in
            # the goal nominally (`or_nominal_landing`): a nominal plan, with its predicted
            # success below robust_fraction, is still better than none, since the executor
            # learns the object from its pokes and replans. Its last poke still lands
            # robust_goal_margin inside the goal region, nominally: at the region's edge, as
            # often in S6, a slightly stickier table strands the object just short of it,
            # beyond reach.
            self.outcome_check = self._outcome_check(problem, ObjectSamples(), fallback=True)
            result = self._solve(problem, termination, np.random.default_rng(seed))
            result.stats.nominal_fallback = True
        if result.plan is not None:
            result.stats.predicted_success = robust.success(
                result.plan.poses[-2], result.plan.actions[-1], result.plan.num_pokes == 1)
        result.stats.robustness_pokes = robust.checked_pokes
        result.stats.planning_time_s = termination.elapsed()
        return result

    def _outcome_check(self, problem: PlanningProblem, samples: ObjectSamples,
                       fallback: bool = False) -> OutcomeCheck:
        """The robustness checks of one request (see `robustness`); the `fallback`'s are
        nominal but keep the goal margin."""
        base, object_ = self.scenario.poking_robot.base, self.scenario.object
        friction, mass = object_.friction, object_.mass
        later = learnt(friction, mass, self.uncertainty, self.settings.robust_learnt_spread)
        return OutcomeCheck(self.rollouts, problem.goal,
                            samples.around(friction, mass, self.uncertainty),
                            samples.around(friction, mass, later),
                            self.settings.robust_fraction, (base[0], base[1]),
                            self.poke_reach(), self.settings.robust_goal_margin,
                            nominal_margin=fallback, bracket=self.settings.robust_bracket)

    def poke_reach(self) -> float:
        """Farthest object centre (m from robot 1's base) from which a poke can still move
        the object, for the dead-end check: the geometric `reach` unless a planner knows the
        arm better."""
        return self.reach

    def max_travel(self) -> float:
        """Farthest (m) one action moves the object beyond the reach, for the goal check: a
        poke's longest slide (`max_slide`) unless a planner's actions go less far."""
        return self.settings.max_slide

    @abc.abstractmethod
    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        """Plan for a validated problem."""

    def out_of_reach(self, pose: PlanarPose) -> bool:
        """Whether the object at `pose` is beyond robot 1's reach: no poke can move it."""
        base = self.scenario.poking_robot.base
        return math.hypot(pose.x - base[0], pose.y - base[1]) > self.reach

    def check_problem(self, problem: PlanningProblem) -> tuple[PlanResult, str] | None:
        """(INVALID_START or INVALID_GOAL, reason) if the problem cannot be planned, else None."""
        start, goal = problem.start, problem.goal
        problem_text = self.start_validity.problem(start)
        if problem_text is not None:
            return PlanResult.INVALID_START, f'start is invalid: {problem_text}'
        if self.out_of_reach(start):
            return (PlanResult.INVALID_START,
                    f'the object at ({start.x:.3f}, {start.y:.3f}) is out of robot 1\'s reach: '
                    f'no contour point is within {self.settings.arm_reach:.2f} m of its base, '
                    'no poke can move it')
        gx, gy = goal.position
        if not all(math.isfinite(v) for v in (gx, gy, goal.tolerance)) or goal.tolerance <= 0.0:
            return PlanResult.INVALID_GOAL, 'goal position or tolerance is not a finite positive number'
        if not self.scenario.table.contains(gx, gy):
            return PlanResult.INVALID_GOAL, f'goal ({gx:.3f}, {gy:.3f}) is off the table'
        yaws = np.linspace(-math.pi, math.pi, 12, endpoint=False)
        if not any(self.validity.is_valid(PlanarPose(gx, gy, float(yaw))) for yaw in yaws):
            return (PlanResult.INVALID_GOAL,
                    f'the object cannot rest at the goal ({gx:.3f}, {gy:.3f}) in any orientation: '
                    f'{self.validity.problem(PlanarPose(gx, gy, 0.0))}')
        base = self.scenario.poking_robot.base
        gap = math.hypot(gx - base[0], gy - base[1]) - goal.tolerance
        farthest = self.reach + self.max_travel()
        if gap > farthest:
            return (PlanResult.INVALID_GOAL,
                    f'goal region is {gap:.2f} m from robot 1, farther than any '
                    f'{self.action_name} can move the object ({farthest:.2f} m)')
        return None
