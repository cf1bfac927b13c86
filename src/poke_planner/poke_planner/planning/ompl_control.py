"""OMPL's kinodynamic planners (ompl.control's RRT, KPIECE1, EST) on the project's forward model.

Baselines for PokeRRT ("why not OMPL's control planners with the same simulator?"): the same
problem, posed the way OMPL's control planners take it, with OMPL's defaults for every
planner parameter.
- State space: SE(2) bounded by the table.
- Control: (arc length along the contour, fraction of the feasible speed range), in
  [0, perimeter] x [0, 1]. It stands for the poke PokeRRT would draw there (`poke_for`: no
  contact near a corner, the hand clearance test, a speed between speed_min and the fastest
  the arm can strike there), without PokeRRT's cone towards q_rand: OMPL's control samplers
  draw a control uniformly, knowing no target.
- One control is one poke: one step (`setMinMaxControlDuration(1, 1)`; by default OMPL would
  apply a control for 1-10 steps, poking the same way up to ten times).
- Propagator: the planner's rollouts (the simulator, as PokeRRT's). A poke that leaves no
  resting pose (the arm cannot make it, it hits an obstacle, drops or tips the object) gives
  a NaN state, which the validity checker refuses, so OMPL drops the motion.
- Validity: `PoseValidity` with the planners' obstacle clearance; the start is valid as it is
  (the object may rest against an obstacle; PokeRRT's root is not checked either).
- Goal: the position within the tolerance, any yaw (OMPL's threshold is the tolerance on the
  position distance); goal samples get a uniform yaw, like PokeRRT's.
- Termination: the request's (time budget, cancel, node limit). The nodes are counted as the
  pokes that end at a valid pose, each of which OMPL's RRT and EST add to their tree; KPIECE1
  keeps fewer (only those that reach a sparsely covered cell), so its count is an upper bound.

Seeds: every OMPL generator is seeded, when built, from one process-wide seed generator
(`RNG.setSeed`), which ignores a seed of 0 once any seed has been drawn. Each request sets it
to a value in [1, 2**31) drawn from the request's own generator (so seed 0 works like any
other) and then builds all its OMPL objects, so the same seed gives the same plan. One OMPL
search at a time per process, then (planner_node plans one request at a time).
Not applied: the robustness checks (`robust_samples`): OMPL's goal and validity checker see a
state, not the poke that led to it, so these planners plan for the nominal object. Pokes are
simulated one at a time (OMPL propagates one control at a time), so `rollout_workers` > 1
only adds round trips.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PlanResult, PokeAction, PokePlan
from poke_interfaces_py.geometry import perimeter
from poke_interfaces_py.scenario import GoalRegion, Scenario
from poke_planner.planning.actions import contact_at, feasible_strikes, speed_range
from poke_planner.planning.base import Planner
from poke_planner.planning.models.hand_clearance import HandClearance
from poke_planner.planning.problem import (
    GraphSnapshot, PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.settings import PlannerSettings

try:
    from ompl import base as ob
    from ompl import control as oc
    from ompl import util as ou
except ImportError:  # the optional extra: the planners say what to install (`unavailable`)
    ob = oc = ou = None

OMPL_REQUIREMENT = 'ompl==2.0.1'
INSTALL_OMPL = 'pip install -r requirements-ompl.txt -c constraints.txt'
OMPL_SEEDS = (1, 2**31)
"""OMPL's seed is drawn from [low, high): never 0, which OMPL ignores once it has seeded."""

GOAL_SAMPLES = 2**32 - 1
"""maxSampleCount of the goal region: unbounded (OMPL's largest unsigned int)."""

NO_POSE = PlanarPose(math.nan, math.nan, math.nan)
"""The state a poke without a resting pose leads to: invalid to every validity check."""

ControlKey = tuple[PlanarPose, float, float]
"""A propagation: the pose it starts from and the control's two values."""


class OMPLControlPlanner(Planner):
    """One of OMPL's control planners, with OMPL's defaults, on this planner's forward model,
    validity and goal region (module docstring). Subclasses name the planner."""

    ompl_planner = ''
    """The planner's class in ompl.control."""

    @classmethod
    def unavailable(cls) -> str | None:
        if oc is not None:
            return None
        return (f'planner {cls.name!r} needs the optional OMPL extra ({OMPL_REQUIREMENT}), '
                f'which is not installed: {INSTALL_OMPL}')

    def __init__(self, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> None:
        super().__init__(scenario, propagators, settings)
        self.hand_clearance = HandClearance(scenario.static_boxes(), settings.d_extend)

    def poke_for(self, pose: PlanarPose, arc_length: float,
                 speed_fraction: float) -> PokeAction | None:
        """The poke a control stands for at `pose`: at the contour point `arc_length` along the
        contour, along its inward normal, at `speed_fraction` of the way from speed_min to the
        fastest speed planned there. None where the arm has no such poke (near a corner, its
        hand would hit an obstacle, no feasible speed of at least speed_min)."""
        settings, object_ = self.settings, self.scenario.object
        contact = contact_at(pose, object_.size, arc_length, settings.corner_margin)
        if contact is None:
            return None
        strikes = feasible_strikes(pose, [contact], object_.half_height, settings.d_extend,
                                   self.hand_clearance, self.rollouts)
        speeds = speed_range(strikes[0][1], settings) if strikes else None
        if speeds is None:
            return None
        low, top = speeds
        return dataclasses.replace(strikes[0][0], speed=low + speed_fraction * (top - low))

    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        search = _Search(self, problem.start)
        seed = int(rng.integers(*OMPL_SEEDS))
        with _ompl_log_level(ou.LOG_NONE):  # its "already seeded" error: every object is new
            ou.RNG.setSeed(seed)
        with _ompl_log_level(ou.LOG_WARN):
            setup = self._setup(problem, search, rng)
            status = setup.solve(ob.PlannerTerminationCondition(
                lambda: termination.should_stop(search.nodes)))
            plan = search.plan(setup.getSolutionPath()) \
                if status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION else None
            graph = _graph(setup, plan)
        search.stats.num_nodes = len(graph.poses)
        return self._result(plan, status, search, termination, graph)

    def _setup(self, problem: PlanningProblem, search: _Search,
               rng: np.random.Generator) -> oc.SimpleSetup:
        """OMPL's problem: spaces, one-step controls, propagator, validity, start, goal and
        the planner, all new (seeded from the process-wide seed just set)."""
        table = self.scenario.table
        space = ob.SE2StateSpace()
        space.setBounds(_bounds((table.x_min, table.x_max), (table.y_min, table.y_max)))
        controls = oc.RealVectorControlSpace(space, 2)
        controls.setBounds(_bounds((0.0, perimeter(self.scenario.object.size)), (0.0, 1.0)))
        setup = oc.SimpleSetup(controls)
        info = setup.getSpaceInformation()
        info.setMinMaxControlDuration(1, 1)
        info.setPropagationStepSize(1.0)
        setup.setStatePropagator(search.propagate)
        setup.setStateValidityChecker(search.is_valid)
        start = space.allocState()
        _set_pose(start, problem.start)
        setup.setStartState(start)
        setup.setGoal(_PositionGoal(info, problem.goal, rng))
        setup.setPlanner(getattr(oc, self.ompl_planner)(info))
        return setup

    def _result(self, plan: PokePlan | None, status: ob.PlannerStatus, search: _Search,
                termination: Termination, graph: GraphSnapshot) -> PlanningResult:
        stats = search.stats
        if plan is not None:
            return PlanningResult(PlanResult.SUCCESS, f'found a plan with {plan.num_pokes} '
                                  f'pokes (OMPL {self.ompl_planner})', plan, stats, graph)
        counts = f'{stats.num_nodes} nodes, {stats.simulated_pokes} simulated pokes'
        if termination.out_of_time():
            return PlanningResult(
                PlanResult.TIMEOUT, f'no plan within the {termination.time_budget_s:.1f} s '
                f'time budget ({counts})', stats=stats, graph=graph)
        limit = (f'the node limit of {termination.max_nodes} nodes'
                 if search.nodes >= termination.max_nodes
                 else f'OMPL {self.ompl_planner} ended with "{status.asString()}"')
        return PlanningResult(PlanResult.NO_PLAN, f'no plan: {limit} ({counts})', stats=stats,
                              graph=graph)


class OMPLRRT(OMPLControlPlanner):
    """OMPL's kinodynamic RRT."""

    name = 'ompl_rrt'
    ompl_planner = 'RRT'


class OMPLKPIECE1(OMPLControlPlanner):
    """OMPL's KPIECE1 (a grid over the default projection: the position)."""

    name = 'ompl_kpiece1'
    ompl_planner = 'KPIECE1'


class OMPLEST(OMPLControlPlanner):
    """OMPL's EST (expansive space trees)."""

    name = 'ompl_est'
    ompl_planner = 'EST'


class _Search:
    """One request's callbacks for OMPL (propagator, validity checker) and what they saw: the
    poke behind every propagation that came to rest, statistics, the nodes OMPL added."""

    def __init__(self, planner: OMPLControlPlanner, start: PlanarPose) -> None:
        self.planner, self.start = planner, start
        self.stats = PlanningStats()
        self.nodes = 1  # the start
        self.pokes: dict[ControlKey, PokeAction] = {}

    def propagate(self, start: ob.State, control: oc.Control, _duration: float,
                  result: ob.State) -> None:
        """OMPL's state propagator: the resting pose after the control's poke, NO_POSE if
        there is none."""
        pose = _pose(start)
        key = (pose, control[0], control[1])
        action = self.planner.poke_for(*key)
        self.stats.iterations += 1
        end = NO_POSE
        if action is not None:
            outcome = next(self.planner.rollouts.outcomes([(pose, action)]))
            self.stats.count(outcome)
            if outcome.ok:
                end = outcome.final_pose
                self.pokes[key] = action
                if self.planner.validity.is_valid(end):
                    self.nodes += 1
        _set_pose(result, end)

    def is_valid(self, state: ob.State) -> bool:
        """OMPL's validity checker: the planners' pose validity; the start as it is."""
        pose = _pose(state)
        return pose == self.start or self.planner.validity.is_valid(pose)

    def plan(self, path: oc.PathControl) -> PokePlan:
        """OMPL's solution path as a plan: its states, and the poke behind each control."""
        poses = tuple(_pose(state) for state in path.getStates())
        actions = tuple(self.pokes[(pose, control[0], control[1])]
                        for pose, control in zip(poses, path.getControls()))
        return PokePlan(actions=actions, poses=poses)


if ob is not None:
    class _PositionGoal(ob.GoalSampleableRegion):
        """The goal region as OMPL's: distance is the position's alone, the threshold its
        tolerance; samples are its centre at a uniform yaw."""

        def __init__(self, info: oc.SpaceInformation, goal: GoalRegion,
                     rng: np.random.Generator) -> None:
            super().__init__(info)
            self.setThreshold(goal.tolerance)
            self.position, self.rng = goal.position, rng

        def distanceGoal(self, state: ob.State) -> float:  # noqa: N802 (OMPL's name)
            return math.hypot(state.getX() - self.position[0], state.getY() - self.position[1])

        def sampleGoal(self, state: ob.State) -> None:  # noqa: N802
            state.setXY(*self.position)
            state.setYaw(float(self.rng.uniform(-math.pi, math.pi)))

        def maxSampleCount(self) -> int:  # noqa: N802
            return GOAL_SAMPLES


def _graph(setup: oc.SimpleSetup, plan: PokePlan | None) -> GraphSnapshot:
    """OMPL's tree (PlannerData) as the planning graph, with the plan's nodes as its path."""
    data = ob.PlannerData(setup.getSpaceInformation())
    setup.getPlannerData(data)
    count = data.numVertices()
    poses = tuple(_pose(data.getVertex(index).getState()) for index in range(count))
    parents = [-1] * count
    for index in range(count):
        for child in data.getEdges(index):
            parents[child] = index
    where = {pose: index for index, pose in reversed(list(enumerate(poses)))}
    path = tuple(where[pose] for pose in plan.poses) if plan is not None else ()
    return GraphSnapshot(poses, tuple(parents), path)


def _pose(state: ob.State) -> PlanarPose:
    return PlanarPose(state.getX(), state.getY(), state.getYaw())


def _set_pose(state: ob.State, pose: PlanarPose) -> None:
    state.setXY(pose.x, pose.y)
    state.setYaw(pose.yaw)


def _bounds(*ranges: tuple[float, float]) -> ob.RealVectorBounds:
    bounds = ob.RealVectorBounds(len(ranges))
    for index, (low, high) in enumerate(ranges):
        bounds.setLow(index, low)
        bounds.setHigh(index, high)
    return bounds


@contextlib.contextmanager
def _ompl_log_level(level: ou.LogLevel) -> Iterator[None]:
    """OMPL's (process-wide) log level for a while: no Info lines on every request."""
    previous = ou.getLogLevel()
    ou.setLogLevel(level)
    try:
        yield
    finally:
        ou.setLogLevel(previous)
