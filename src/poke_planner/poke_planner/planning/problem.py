"""What a planner is asked and what it answers: problem, termination, result, statistics.

Modelled on OMPL's split: a ProblemDefinition (start + goal region in a scenario), a
termination condition (time budget and node cap), and a status code from a small fixed
vocabulary with a sentence a person understands.
"""
from __future__ import annotations

import math

import time
from dataclasses import dataclass, field

from poke_interfaces_py.domain import PlanarPose, PlanResult, PokePlan
from poke_interfaces_py.outcome import PokeOutcome
from poke_interfaces_py.scenario import GoalRegion, Scenario


@dataclass(frozen=True)
class PlanningProblem:
    """Move the object of `scenario` from `start` into `goal`."""

    scenario: Scenario
    start: PlanarPose
    goal: GoalRegion

    @classmethod
    def from_scenario(cls, scenario: Scenario, tolerance: float | None = None) -> PlanningProblem:
        """The scenario's own task, optionally with another goal tolerance."""
        goal = scenario.goal if tolerance is None else GoalRegion(scenario.goal.position, tolerance)
        return cls(scenario, scenario.object.start, goal)


class Termination:
    """Stop when the wall-clock budget is spent or the graph holds `max_nodes` nodes."""

    def __init__(self, time_budget_s: float, max_nodes: int) -> None:
        self.time_budget_s = time_budget_s
        self.max_nodes = max_nodes
        self.started = time.monotonic()

    def elapsed(self) -> float:
        return time.monotonic() - self.started

    def out_of_time(self) -> bool:
        return self.elapsed() >= self.time_budget_s

    def should_stop(self, num_nodes: int) -> bool:
        return self.out_of_time() or num_nodes >= self.max_nodes


class CutShort(Termination):
    """`termination`, ended earlier once `deadline` seconds have elapsed since it started."""

    def __init__(self, termination: Termination, deadline: float) -> None:
        super().__init__(termination.time_budget_s, termination.max_nodes)
        self.started = termination.started
        self._termination, self._deadline = termination, deadline

    def out_of_time(self) -> bool:
        return self._termination.out_of_time() or self.elapsed() >= self._deadline


@dataclass
class PlanningStats:
    """Counters every planner reports."""

    planning_time_s: float = 0.0
    num_nodes: int = 0
    simulated_pokes: int = 0
    arm_blocked_pokes: int = 0  # of those, the ones an arm collision stopped
    iterations: int = 0
    initial_pokes: int | None = None  # pokes of the first solution found (anytime planners)
    predicted_success: float = math.nan  # fraction of object samples the last poke reaches
    # the goal in (NaN: not checked, robust_samples = 0)
    robustness_pokes: int = 0  # pokes re-simulated under the object samples
    nominal_fallback: bool = False  # no plan passed the robustness checks: planned nominally
    restarts: int = 0  # times the search threw its tree away and started over (informed)

    def count(self, outcome: PokeOutcome) -> None:
        """Count a rollout: simulated unless it was infeasible, and apart those the arm's
        collision stopped (a start from which every poke was one or the other cannot be
        moved by robot 1)."""
        if outcome.infeasibility is None:
            self.simulated_pokes += 1
            self.arm_blocked_pokes += outcome.arm_collision


@dataclass(frozen=True)
class GraphSnapshot:
    """The planning graph for visualisation: node poses and each node's parent (-1 = root)."""

    poses: tuple[PlanarPose, ...] = ()
    parents: tuple[int, ...] = ()
    path: tuple[int, ...] = ()


@dataclass(frozen=True)
class PlanningResult:
    """A planner's answer: status word, reason, plan on success, statistics, graph."""

    status: PlanResult
    reason: str
    plan: PokePlan | None = None
    stats: PlanningStats = field(default_factory=PlanningStats)
    graph: GraphSnapshot = field(default_factory=GraphSnapshot)
    unmovable: bool = False  # no poke of robot 1 can move the object from the start

    @property
    def succeeded(self) -> bool:
        return self.status is PlanResult.SUCCESS
