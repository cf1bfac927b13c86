"""PokeRRT (SPEC §6): a kinodynamic RRT over resting object poses with a simulator in the loop.

Two departures from SPEC §6, both for S6, where the goal lies beyond the arm's reach:
uniform samples stay within robot 1's reach (`ConfigurationSampler`), and the goal sample's
"nearest node" skips nodes whose extension towards the goal already failed
(`PokeTree.record_extension`). One shortcut that keeps the method: candidates whose hand the
hand clearance test puts inside an obstacle are dropped before their IK is solved (the
simulator would refuse them; in calibration it never refused a feasible strike).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from poke_interfaces_py.domain import Action, PlanarPose, PlanResult
from poke_interfaces_py.geometry import distance
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.actions import (
    candidate_contacts, feasible_strikes, sample_speeds,
)
from poke_planner.planning.base import Planner
from poke_planner.planning.models.hand_clearance import HandClearance
from poke_planner.planning.problem import PlanningProblem, PlanningResult, PlanningStats, Termination
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.sampling import ConfigurationSampler
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tree import PokeTree, fewest_pokes
from poke_planner.planning.tunnel_traps import TunnelTraps

MIN_PROGRESS = 1e-3  # a poke that moves the object less than this (m) adds no node


class PokeRRT(Planner):
    """Grow a tree of poses by the poke that lands closest to q_rand; stop in the goal."""

    name = 'pokerrt'

    def __init__(self, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> None:
        super().__init__(scenario, propagators, settings)
        # Candidates whose hand would hit an obstacle are dropped before IK is paid for.
        self.hand_clearance = HandClearance(scenario.static_boxes(), settings.d_extend)
        self.traps = TunnelTraps(scenario, settings, self.hand_clearance, self.rollouts,
                                 MIN_PROGRESS)

    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        tree = PokeTree(problem.start, self.settings.yaw_weight)
        stats = PlanningStats()
        goal_nodes = self.grow(tree, problem, termination, rng, stats, stop_at_goal=True)
        return self.result(tree, self.or_nominal_landing(tree, goal_nodes, problem, stats),
                           problem, termination, stats)

    def or_nominal_landing(self, tree: PokeTree, goal_nodes: list[int],
                           problem: PlanningProblem, stats: PlanningStats) -> list[int]:
        """`goal_nodes`; if there are none, the best poke the robustness checks turned down
        that lands in the goal region nominally (fewest pokes, then closest to the goal's
        centre), added to the tree as the plan's last: the nominal fallback's plan from the
        tree the robust search grew, instead of a second search (`stats.nominal_fallback`)."""
        candidates = [] if goal_nodes else self.nominal_landings_from(tree)
        if not candidates:
            return goal_nodes
        centre = problem.goal.position
        parent, action, pose = min(candidates, key=lambda c: (
            tree.nodes[c[0]].pokes, math.dist(c[2].position(), centre)))
        stats.nominal_fallback = True
        return [tree.add(pose, parent, action)]

    def nominal_landings_from(self, tree: PokeTree) -> list[tuple[int, Action, PlanarPose]]:
        """The pokes the robustness checks turned down that land in the goal region nominally
        and start from a node of `tree`: (that node, the poke, where it lands)."""
        nodes = {node.pose: i for i, node in enumerate(tree.nodes)}
        return [(nodes[start], action, pose) for (start, action), pose
                in self.outcome_check.nominal_landings.items() if start in nodes]

    def grow(self, tree: PokeTree, problem: PlanningProblem, termination: Termination,
             rng: np.random.Generator, stats: PlanningStats, stop_at_goal: bool) -> list[int]:
        """Extend `tree` until a node reaches the goal (or termination); the goal nodes found."""
        sampler = self.sampler(problem, rng, self.settings.goal_bias)
        goal_nodes: list[int] = []
        while not termination.should_stop(len(tree)):
            stats.iterations += 1
            target, is_goal = sampler.sample()
            near = tree.nearest(target, position_only=is_goal, towards_goal=is_goal)
            if near is None:
                if is_goal and tree.active[:len(tree)].any():
                    continue  # every node failed towards the goal: explore until one is added
                break
            actions = self.candidate_actions(tree.nodes[near].pose, target, rng)
            weight = 0.0 if is_goal else self.settings.yaw_weight
            new = self.extend(tree, near, actions, lambda pose: distance(pose, target, weight),
                              problem, termination, stats)
            tree.record_extension(near, new is not None, self.settings.max_extension_failures,
                                  towards_goal=is_goal)
            if new is not None:
                self.connect(tree, new, termination, stats)
            if new is not None and self.reached(tree, new):
                goal_nodes.append(new)
                if stop_at_goal:
                    break
        return goal_nodes

    def connect(self, tree: PokeTree, new: int, termination: Termination,
                stats: PlanningStats) -> None:
        """Reconnect the tree around its new node `new`: PokeRRT keeps the tree as it grew
        (PokeRRT* chooses the new node's parent and rewires its neighbours)."""

    def usable(self, start: PlanarPose, action: Action, pose: PlanarPose,
               first: bool) -> bool:
        """Whether the resting pose `pose` of `action` from `start` (the plan's `first` poke
        or a later one) may join the tree: clear of obstacles and on the table, and not a
        likely dead end: under a tunnel's lintel where no poke moves the object (unless it is
        in the goal region), or beyond robot 1's reach."""
        return (self.validity.is_valid(pose)
                and (not self.traps.traps(pose) or self.outcome_check.goal.contains(pose))
                and self.outcome_check.keeps_within_reach(start, action, pose, first))

    def reached(self, tree: PokeTree, node: int) -> bool:
        """Whether tree node `node` counts as reaching the goal (robustly, with samples)."""
        child = tree.nodes[node]
        return child.parent >= 0 and self.outcome_check.reaches_goal(
            tree.nodes[child.parent].pose, child.action, child.pose, child.pokes == 1)

    def candidate_actions(self, pose: PlanarPose, target: PlanarPose,
                          rng: np.random.Generator) -> list[Action]:
        """Cone-filtered contact points with speeds drawn within their feasible range; contacts
        whose hand is predicted to hit an obstacle (`HandClearance`) skip the IK check."""
        settings, object_ = self.settings, self.scenario.object
        contacts = candidate_contacts(pose, target, object_.size, settings, rng)
        strikes = feasible_strikes(pose, contacts, object_.half_height, settings.d_extend,
                                   self.hand_clearance, self.rollouts)
        return [dataclasses.replace(probe, speed=speed) for probe, limit in strikes
                for speed in sample_speeds(limit, settings, rng)]

    def sampler(self, problem: PlanningProblem, rng: np.random.Generator,
                goal_bias: float) -> ConfigurationSampler:
        base = self.scenario.poking_robot.base
        return ConfigurationSampler(self.scenario.table, problem.goal, goal_bias,
                                    self.settings.sample_margin, rng, (base[0], base[1]),
                                    self.reach)

    def extend(self, tree: PokeTree, near: int, actions: list[Action],
               score: Callable[[PlanarPose], float], problem: PlanningProblem,
               termination: Termination, stats: PlanningStats) -> int | None:
        """Simulate `actions` from node `near`; add the valid result of lowest `score` (its
        distance to q_rand), or the first result inside the goal region."""
        start = tree.nodes[near].pose
        best: tuple[float, PlanarPose, Action] | None = None
        outcomes = self.rollouts.outcomes([(start, action) for action in actions])
        for action in actions:
            if termination.out_of_time():
                break
            outcome = next(outcomes)
            stats.count(outcome)
            if not outcome.ok or outcome.final_pose.distance_to(start) < MIN_PROGRESS:
                continue
            pose = outcome.final_pose
            first = tree.nodes[near].pokes == 0
            if not self.usable(start, action, pose, first):
                continue
            if self.outcome_check.reaches_goal(start, action, pose, first):
                best = (-1.0, pose, action)
                break
            d = score(pose)
            if best is None or d < best[0]:
                best = (d, pose, action)
        if best is None:
            return None
        return tree.add(best[1], near, best[2])

    def result(self, tree: PokeTree, goal_nodes: list[int], problem: PlanningProblem,
               termination: Termination, stats: PlanningStats) -> PlanningResult:
        stats.num_nodes = len(tree)
        if goal_nodes:
            best = fewest_pokes(tree, goal_nodes, problem.goal.position)
            plan = tree.plan_to(best)
            return PlanningResult(PlanResult.SUCCESS,
                                  f'found a plan with {plan.num_pokes} pokes', plan, stats,
                                  tree.snapshot(tree.path_to(best)))
        if termination.out_of_time():
            return PlanningResult(
                PlanResult.TIMEOUT,
                f'no plan within the {termination.time_budget_s:.1f} s time budget '
                f'({len(tree)} nodes, {stats.simulated_pokes} simulated pokes)',
                stats=stats, graph=tree.snapshot())
        root = tree.nodes[0].pose
        # The root retired and every one of its pokes was infeasible or swept the arm into
        # something: the arm cannot make them (as with a box left straddling S5's tunnel, the
        # hand blocked on both sides). Pokes the object itself spoiled (it hit an obstacle,
        # left the table, tipped) mean a boxed-in object, not an unmovable one.
        unmovable = len(tree) == 1 and not tree.active[0] and \
            stats.simulated_pokes == stats.arm_blocked_pokes
        if len(tree) >= termination.max_nodes:
            limit = f'the node limit of {termination.max_nodes} nodes'
        elif unmovable:
            limit = (f'no poke of robot 1 moves the object at ({root.x:.3f}, {root.y:.3f}): '
                     'every one tried from there was infeasible or swept the arm into an '
                     'obstacle')
        else:
            limit = 'every node of the tree failed to extend'
        return PlanningResult(
            PlanResult.NO_PLAN, f'no plan: {limit} ({stats.simulated_pokes} simulated pokes)',
            stats=stats, graph=tree.snapshot(), unmovable=unmovable)
