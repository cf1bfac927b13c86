"""PokeRRT* as the journal describes it: PokeRRT with choose-parent and rewiring by poke count.

After PokeRRT's extension adds q_new (from its nearest node), the nodes within r of q_new
(r = the mean displacement of random pokes, the journal's radius, from the same data set of
random pokes the informed planner uses) are reconnected by poke count:
- choose-parent: a neighbour with fewer pokes than q_new's parent becomes its parent if a poke
  from it lands where q_new rests. The journal's Δq proposal: the data-set poke predicted to
  land closest to q_new from the neighbour (q'_new = q_near ⊕ Δq) is re-simulated there, and
  the edge is accepted if it lands within `reconnect_tolerance` of q_new's position (at
  whatever yaw: the goal is a position, and a node's yaw is where its poke left it); q_new
  then rests where that poke really lands.
- rewiring: a neighbour that needs more than one poke more than q_new is re-parented to q_new
  the same way, with its subtree (`PokeTree.reconnect`).
At most `reconnect_candidates` neighbours are re-simulated for each, fewest pokes first for
choose-parent and most pokes first for rewiring.
A kinodynamic edge cannot be steered exactly: re-simulating a proposal and accepting it within
a tolerance is the journal's answer, and a rewired subtree's poses are carried rigidly, not
simulated. So a plan is replayed from the start in the planner's own forward model before it
is accepted, and its poses are the replay's; a plan whose replay misses the goal is dropped and
the search goes on. As an RRT* it is anytime: after the first plan it grows on, collecting
goal nodes, for `refine_time_fraction` of the time the first plan took (at most
`refine_time_s`, the informed planner's refinement budget), and returns the plan with the
fewest pokes, replayed once more since a later rewiring may have moved its nodes.
"""
from __future__ import annotations

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.models.poke_dataset import PokeDataset, load_or_generate
from poke_planner.planning.pokerrt import MIN_PROGRESS, PokeRRT
from poke_planner.planning.problem import (
    CutShort, PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tree import PokeTree, fewest_pokes


class PokeRRTStar(PokeRRT):
    """PokeRRT whose new nodes choose the parent with the fewest pokes and rewire their
    neighbours (see the module docstring)."""

    name = 'pokerrt_star'

    def __init__(self, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> None:
        super().__init__(scenario, propagators, settings)
        self._dataset: PokeDataset | None = None

    @property
    def dataset(self) -> PokeDataset:
        """The random-poke data set (r and the Δq proposals), loaded or generated on first use."""
        if self._dataset is None:
            self._dataset = load_or_generate(self.scenario, self.settings, self.rollouts)
        return self._dataset

    def prepare(self) -> None:
        self._dataset = self.dataset
        super().prepare()

    def object_changed(self, previous: tuple[float, float]) -> None:
        """Another object slides differently: its data set is loaded (or simulated) on use."""
        self._dataset = None

    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        tree = PokeTree(problem.start, self.settings.yaw_weight)
        stats = PlanningStats()
        goal_nodes = self.grow(tree, problem, termination, rng, stats, stop_at_goal=True)
        if goal_nodes:
            stats.initial_pokes = tree.nodes[goal_nodes[0]].pokes
            found = termination.elapsed()
            refine = min(self.settings.refine_time_s, self.settings.refine_time_fraction * found)
            goal_nodes += self.grow(tree, problem, CutShort(termination, found + refine), rng, stats,
                                    stop_at_goal=False)
        while goal_nodes:
            best = fewest_pokes(tree, goal_nodes, problem.goal.position)
            if self._replayed(tree, best):
                return self.result(tree, [best], problem, termination, stats)
            goal_nodes.remove(best)
        return self.result(tree, [], problem, termination, stats)

    def connect(self, tree: PokeTree, new: int, termination: Termination,
                stats: PlanningStats) -> None:
        radius = self.dataset.mean_displacement
        pokes = tree.poke_counts()
        close = (tree.distances(tree.nodes[new].pose) <= radius) & tree.active[:len(tree)]
        close[new] = False
        parent = tree.nodes[new].parent
        cheaper = np.flatnonzero(close & (pokes < pokes[parent]))
        for neighbour in self._first(cheaper, pokes[cheaper]):
            if termination.out_of_time() or self._reconnect(tree, new, neighbour, stats):
                break
        dearer = np.flatnonzero(close & (pokes > tree.nodes[new].pokes + 1))
        for neighbour in self._first(dearer, -pokes[dearer]):
            if termination.out_of_time():
                break
            self._reconnect(tree, neighbour, new, stats)

    def _first(self, nodes: np.ndarray, keys: np.ndarray) -> list[int]:
        """The first `reconnect_candidates` of `nodes` by `keys` (ties: the older node)."""
        order = np.lexsort((nodes, keys))
        return [int(nodes[i]) for i in order[:self.settings.reconnect_candidates]]

    def _reconnect(self, tree: PokeTree, node: int, parent: int, stats: PlanningStats) -> bool:
        """Re-simulate the data-set poke from `parent` predicted to land closest to `node`;
        if it lands within reconnect_tolerance, `node` hangs from `parent` from now on."""
        start, target = tree.nodes[parent].pose, tree.nodes[node].pose
        action = self._proposal(start, target)
        outcome = next(self.rollouts.outcomes([(start, action)]))
        stats.count(outcome)
        if not outcome.ok or outcome.final_pose.distance_to(start) < MIN_PROGRESS:
            return False
        pose = outcome.final_pose
        if pose.distance_to(target) > self.settings.reconnect_tolerance \
                or not self.usable(start, action, pose, tree.nodes[parent].pokes == 0):
            return False
        tree.reconnect(node, parent, action, pose)
        return True

    def _proposal(self, start: PlanarPose, target: PlanarPose) -> PokeAction:
        """The data-set poke whose predicted landing from `start` is closest to `target`'s
        position."""
        predicted = self.dataset.predict(start)
        miss = np.hypot(predicted[:, 0] - target.x, predicted[:, 1] - target.y)
        return self.dataset.action(int(np.argmin(miss)), start, self.settings.d_extend,
                                   self.scenario.object.half_height)

    def reached(self, tree: PokeTree, node: int) -> bool:
        """In the goal region once the path to `node` is replayed from the start."""
        return super().reached(tree, node) and self._replayed(tree, node)

    def _replayed(self, tree: PokeTree, node: int) -> bool:
        """Replay the path to `node` from the start: its poses become the replay's, and it
        counts only if it still reaches the goal (else `node` retires)."""
        path = tree.path_to(node)
        pose = tree.nodes[path[0]].pose
        for parent, child in zip(path, path[1:]):
            action = tree.nodes[child].action
            outcome = next(self.rollouts.outcomes([(pose, action)]))
            if not outcome.ok:
                tree.active[node] = False
                return False
            pose = outcome.final_pose
            if pose != tree.nodes[child].pose:  # moved by a rewiring: the replay's pose wins
                tree.reconnect(child, parent, action, pose)
        if super().reached(tree, node):
            return True
        tree.active[node] = False
        return False
