"""PokeRRT* (journal version): PokeRRT, then anytime refinement towards fewer pokes.

It starts from the PokeRRT tree and its first solution, then keeps growing the same tree for
`refine_time_s` with these changes, and returns the plan with the fewest pokes seen:
- choose-parent by poke count: for a uniform q_rand, among the nodes within r of it
  (r = mean displacement of random pokes) the one with the fewest pokes, nearest first among
  equals; for the goal sample, the node with the lowest pokes + (distance to the goal region
  / a long poke's displacement), a best-first (A*-like) choice;
- Δq proposals: the random-poke data set predicts q'_new = q_near ⊕ Δq for each of its pokes;
  the `delta_q_proposals` predictions closest to q_rand are re-simulated as the edge
  (cone-filtered candidates are the fall-back when none of them is valid);
- rewiring by poke count: a new node makes every node within `rewire_radius_fraction` · r of
  it that needs more pokes inactive, and nodes that cannot beat the best plan even if every
  further poke went as far as the farthest random poke are never extended (branch and bound).
Departure from the journal, on purpose: kinodynamic edges cannot be reconnected exactly, so
"rewiring" prunes dominated nodes instead of re-parenting them (the idea of SST's witnesses).
Because it starts from PokeRRT's tree, it never returns more pokes than PokeRRT did.
"""
from __future__ import annotations

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.scenario import Scenario
from poke_planner.poke_dataset import PokeDataset, load_or_generate
from poke_planner.pokerrt import PokeRRT
from poke_planner.problem import PlanningProblem, PlanningResult, PlanningStats, Termination
from poke_planner.propagator import Propagator
from poke_planner.settings import PlannerSettings
from poke_planner.tree import PokeTree
from poke_sim_bridge.contour import contour_point, make_poke


class PokeRRTStar(PokeRRT):
    name = 'pokerrt_star'

    def __init__(self, scenario: Scenario, settings: PlannerSettings = PlannerSettings(),
                 propagator: Propagator | None = None) -> None:
        super().__init__(scenario, settings, propagator)
        self._dataset: PokeDataset | None = None

    @property
    def dataset(self) -> PokeDataset:
        """The random-poke data set, loaded or generated on first use."""
        if self._dataset is None:
            self._dataset = load_or_generate(self.scenario, self.settings, self.propagator)
        return self._dataset

    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        dataset = self.dataset
        tree = PokeTree(problem.start, self.settings.yaw_weight)
        stats = PlanningStats()
        goal_nodes = self.grow(tree, problem, termination, rng, stats, stop_at_goal=True)
        if goal_nodes:
            stats.initial_pokes = tree.nodes[goal_nodes[0]].pokes
            refine_end = termination.elapsed() + self.settings.refine_time_s
            goal_nodes += self.refine(tree, problem, termination, refine_end, dataset, rng, stats,
                                      best=stats.initial_pokes)
        return self.result(tree, goal_nodes, termination, stats)

    def refine(self, tree: PokeTree, problem: PlanningProblem, termination: Termination,
               refine_end: float, dataset: PokeDataset, rng: np.random.Generator,
               stats: PlanningStats, best: int) -> list[int]:
        """Grow towards plans with fewer than `best` pokes until `refine_end`; new goal nodes."""
        sampler = self.sampler(problem, rng)
        goal_nodes: list[int] = []
        while termination.elapsed() < refine_end and not termination.should_stop(len(tree)):
            stats.iterations += 1
            target, is_goal = sampler.sample()
            near = self.choose_parent(tree, target, is_goal, dataset, problem, best)
            if near is None:
                break  # no node can lead to a plan with fewer pokes
            pose = tree.nodes[near].pose
            new = None
            for actions in (self.delta_q_actions(pose, target, dataset),
                            self.candidate_actions(pose, target, rng)):
                new = self.extend(tree, near, actions, target, is_goal, problem, termination, stats)
                if new is not None:
                    break
            tree.record_extension(near, new is not None, self.settings.max_extension_failures)
            if new is None:
                continue
            self.rewire(tree, new, self.settings.rewire_radius_fraction * dataset.mean_displacement)
            if problem.goal.contains(tree.nodes[new].pose):
                goal_nodes.append(new)
                best = min(best, tree.nodes[new].pokes)
        return goal_nodes

    def choose_parent(self, tree: PokeTree, target: PlanarPose, is_goal: bool,
                      dataset: PokeDataset, problem: PlanningProblem, best: int) -> int | None:
        """The node to extend towards `target` (see the module docstring), or None when no
        active node can still lead to a plan with fewer than `best` pokes."""
        pokes = np.array([n.pokes for n in tree.nodes])
        goal = PlanarPose(problem.goal.position[0], problem.goal.position[1], 0.0)
        gap = np.maximum(0.0, tree.distances(goal, position_only=True) - problem.goal.tolerance)
        lower_bound = pokes + np.maximum(1, np.ceil(gap / (1.2 * dataset.max_displacement)))
        usable = tree.active[:len(tree)] & (lower_bound < best)
        if not usable.any():
            return None
        candidates = np.flatnonzero(usable)
        if is_goal:
            score = pokes[candidates] + gap[candidates] / dataset.long_displacement
            return int(candidates[np.lexsort((gap[candidates], score))[0]])
        distances = tree.distances(target, position_only=True)[candidates]
        near = distances <= dataset.mean_displacement
        if near.any():
            close = candidates[near]
            return int(close[np.lexsort((distances[near], pokes[close]))[0]])
        return int(candidates[np.argmin(distances)])

    def delta_q_actions(self, pose: PlanarPose, target: PlanarPose,
                        dataset: PokeDataset) -> list[PokeAction]:
        """The data set's pokes whose predicted result q_near ⊕ Δq is closest to `target`."""
        predicted = dataset.predict(pose)
        gap = np.hypot(predicted[:, 0] - target.x, predicted[:, 1] - target.y)
        size, height = self.scenario.object.size, self.scenario.object.half_height
        actions = []
        for row in dataset.rows[np.argsort(gap)[:self.settings.delta_q_proposals]]:
            point, normal, _ = contour_point(pose, size, float(row[0]))
            actions.append(make_poke(point, normal, float(row[1]), self.settings.d_extend, height))
        return actions

    @staticmethod
    def rewire(tree: PokeTree, new: int, radius: float) -> None:
        """Deactivate nodes within `radius` of node `new` that need more pokes than it."""
        node = tree.nodes[new]
        close = tree.distances(node.pose, position_only=True) <= radius
        pokes = np.array([n.pokes for n in tree.nodes])
        tree.active[:len(tree)] &= ~(close & (pokes > node.pokes))
        tree.active[new] = True

