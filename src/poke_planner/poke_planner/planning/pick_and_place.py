"""The pick-and-place baseline (SPEC §7-8): one grasp, carry and place, executed open loop.

The paper: "Pick-and-Place is performed in an open-loop manner with predefined grasps for
known objects"; it fails in S4 (the object is too wide for the gripper) and in S6 (the goal
is out of robot 1's reach). The plan is a single `PickPlaceAction`:
- grasps: from above, the fingers closing across the object's narrower horizontal side, the
  hand at either of the two yaws that do so (the box's predefined grasps);
- places: the goal position first, then points on rings inside the goal region (PLACE_RINGS
  of its tolerance, PLACE_DIRECTIONS each, those nearest robot 1 first), each with the
  object turned by each of PLACE_TURNS, where the object may rest (`PoseValidity`): S1's
  goal centre lies 0.806 m from robot 1, just beyond where its hand reaches the table
  (about 0.80 m), so S1-S3 place the box a quarter of the tolerance nearer robot 1;
- the lift: the object's bottom LIFT_CLEARANCE above the tallest obstacle (S5's 15 cm
  divider), at least MIN_LIFT.
Every candidate goes to the forward model, place-major in that order, which refuses it (the
object too wide across the fingers, a grasp or place out of reach, the open hand in
collision) or simulates it; the first that leaves the object usable in the goal region is
the plan. None: NO_PLAN, or INVALID_GOAL when every grasp the arm can make failed only
because no place in the goal region is within reach (S6).

Nothing is random: `rng` is not used, and the same problem gives the same plan. The object
samples of the robustness checks are not used either: a carried object does not slide, so
its friction and mass hardly matter (`_outcome_check`).
"""
from __future__ import annotations

import math

import numpy as np

from poke_interfaces_py.domain import PickPlaceAction, PlanarPose, PlanResult, PokePlan, wrap_angle
from poke_interfaces_py.outcome import InfeasibleKind, PokeOutcome
from poke_planner.planning.base import Planner
from poke_planner.planning.problem import (
    PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.robustness import ObjectSamples, OutcomeCheck

PLACE_RINGS = (0.25, 0.5, 0.75)
"""Radii, as fractions of the goal tolerance, of the rings of places tried after the goal
position: the object still lands at least a quarter of the tolerance inside the region."""
PLACE_DIRECTIONS = 8
"""Places per ring."""
PLACE_TURNS = (0.0, math.pi / 2.0, -math.pi / 2.0)
"""Turns (rad) of the object between its grasp and its place, tried in this order."""
MIN_LIFT = 0.10
"""m: the lowest the object's bottom is carried above the table."""
LIFT_CLEARANCE = 0.03
"""m: how far the object's bottom is carried above the tallest obstacle."""
GRASP_KINDS = frozenset({InfeasibleKind.GRASP_TOO_WIDE, InfeasibleKind.GRASP_UNREACHABLE,
                         InfeasibleKind.GRASP_COLLISION})
"""Refusals that depend on the grasp alone, whatever the place."""


class PickAndPlace(Planner):
    """Plans one open-loop pick-and-place with predefined grasps (the paper's baseline)."""

    name = 'pick_and_place'
    plans_pokes = False

    def _outcome_check(self, problem: PlanningProblem, samples: ObjectSamples,
                       fallback: bool = False) -> OutcomeCheck:
        """The nominal check whatever the samples: a pick-and-place is not re-simulated
        under other frictions and masses."""
        return super()._outcome_check(problem, ObjectSamples(), fallback)

    def grasp_yaws(self, pose: PlanarPose) -> tuple[float, float]:
        """The hand yaws (world) of the predefined grasps of the object resting at `pose`:
        the fingers (along the hand's y axis) closing across its narrower side."""
        size = self.scenario.object.size
        across = pose.yaw if size[0] <= size[1] else pose.yaw + math.pi / 2.0
        return wrap_angle(across + math.pi / 2.0), wrap_angle(across - math.pi / 2.0)

    def lift_height(self) -> float:
        """How high (m) the object's bottom is carried: above every obstacle."""
        tops = [box.base_z + box.size[2] for box in self.scenario.static_boxes()]
        return max([MIN_LIFT, *(top + LIFT_CLEARANCE for top in tops)])

    def places(self, problem: PlanningProblem) -> list[PlanarPose]:
        """Where the object may be set down in the goal region, in the order tried."""
        goal, start = problem.goal, problem.start
        base = self.scenario.poking_robot.base
        points = [goal.position]
        for ring in PLACE_RINGS:
            circle = [(goal.position[0] + ring * goal.tolerance * math.cos(angle),
                       goal.position[1] + ring * goal.tolerance * math.sin(angle))
                      for angle in np.linspace(0.0, 2.0 * math.pi, PLACE_DIRECTIONS,
                                               endpoint=False)]
            points.extend(sorted(circle, key=lambda p: math.hypot(p[0] - base[0],
                                                                  p[1] - base[1])))
        poses = [PlanarPose(x, y, wrap_angle(start.yaw + turn))
                 for x, y in points for turn in PLACE_TURNS]
        return [pose for pose in poses if self.validity.is_valid(pose)]

    def candidates(self, problem: PlanningProblem) -> list[PickPlaceAction]:
        """Every pick-and-place tried, place-major (the goal position first)."""
        lift, start = self.lift_height(), problem.start
        return [PickPlaceAction(start, yaw, place, lift)
                for place in self.places(problem) for yaw in self.grasp_yaws(start)]

    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        stats = PlanningStats()
        refusals: dict[InfeasibleKind, str] = {}  # the first reason of each kind
        refused_grasps: set[float] = set()  # grasp yaws refused whatever the place
        unreachable_places: set[PlanarPose] = set()
        misses = 0
        for action in self.candidates(problem):
            if action.grasp_yaw in refused_grasps:
                continue
            if termination.out_of_time():
                return PlanningResult(PlanResult.TIMEOUT, 'the time budget ran out before a '
                                      f'pick-and-place was found ({stats.iterations} tried)',
                                      stats=stats)
            outcome = next(self.rollouts.outcomes([(problem.start, action)]))
            stats.iterations += 1
            stats.count(outcome)
            if outcome.infeasibility is not None:
                kind = outcome.infeasibility.kind
                refusals.setdefault(kind, outcome.infeasibility.reason)
                if kind in GRASP_KINDS:
                    refused_grasps.add(action.grasp_yaw)
                elif kind is InfeasibleKind.PLACE_UNREACHABLE:
                    unreachable_places.add(action.place_pose)
            elif _lands(outcome, problem):
                stats.num_nodes = 2
                plan = PokePlan((action,), (problem.start, outcome.final_pose))
                return PlanningResult(PlanResult.SUCCESS, _planned(action, outcome, problem),
                                      plan, stats)
            else:
                misses += 1
        return _no_plan(refusals, len(unreachable_places), misses, stats)


def _lands(outcome: PokeOutcome, problem: PlanningProblem) -> bool:
    """Whether a simulated pick-and-place left the object usable in the goal region."""
    return outcome.ok and problem.goal.contains(outcome.final_pose)


def _planned(action: PickPlaceAction, outcome: PokeOutcome, problem: PlanningProblem) -> str:
    pose = outcome.final_pose
    return (f'one pick-and-place: grasp at hand yaw {math.degrees(action.grasp_yaw):.0f}°, '
            f'place at ({action.place_pose.x:.3f}, {action.place_pose.y:.3f}), the object '
            f'landing {math.dist(pose.position(), problem.goal.position):.3f} m from '
            f'the goal ({outcome.sim_time:.1f} s simulated)')


def _no_plan(refusals: dict[InfeasibleKind, str], unreachable_places: int, misses: int,
             stats: PlanningStats) -> PlanningResult:
    """The answer when no candidate reached the goal region (`refusals`: the first reason
    the forward model gave for each kind of refusal; `misses`: candidates simulated that
    did not): why."""
    if not refusals and not misses:
        return PlanningResult(PlanResult.INVALID_GOAL, 'the object cannot be set down '
                              'anywhere in the goal region (obstacles, table edge)', stats=stats)
    if not misses and set(refusals) <= GRASP_KINDS:
        return PlanningResult(PlanResult.NO_PLAN, 'no predefined grasp of the object is '
                              'possible: ' + '; '.join(refusals.values()), stats=stats)
    if not misses and set(refusals) <= GRASP_KINDS | {InfeasibleKind.PLACE_UNREACHABLE}:
        return PlanningResult(PlanResult.INVALID_GOAL, 'the goal region is out of robot 1\'s '
                              f'reach: the arm reaches none of the {unreachable_places} places '
                              f'tried in it ({refusals[InfeasibleKind.PLACE_UNREACHABLE]})',
                              stats=stats)
    why = '; '.join(f'{kind.value}: {reason}' for kind, reason in refusals.items())
    return PlanningResult(PlanResult.NO_PLAN, 'no pick-and-place reaches the goal region: '
                          f'{misses} simulated left the object outside it or collided'
                          + (f'; the others were refused ({why})' if why else ''), stats=stats)
