"""PokeRRT* as the journal describes it: PokeRRT with choose-parent and rewiring by poke count.

After PokeRRT's extension adds q_new (from its nearest node), the nodes within r of q_new
(r = the mean displacement of random pokes, the journal's radius, from the same data set of
random pokes the informed planner uses) are reconnected by poke count:
- choose-parent: a neighbour with fewer pokes than q_new's parent becomes its parent if a poke
  from it lands where q_new rests. The journal's Δq proposal: the data-set poke predicted to
  land closest to q_new from the neighbour (q'_new = q_near ⊕ Δq) is re-simulated there, and
  the edge is accepted if it lands within `reconnect_tolerance` of q_new; q_new then rests
  where that poke really lands.
- rewiring: a neighbour that needs more than one poke more than q_new is re-parented to q_new
  the same way, with its subtree (`PokeTree.reconnect`).
At most `reconnect_candidates` neighbours are re-simulated for each, fewest pokes first for
choose-parent and most pokes first for rewiring.
A kinodynamic edge cannot be steered exactly: re-simulating a proposal and accepting it within
a tolerance is the journal's answer, and a rewired subtree's poses are carried rigidly, not
simulated. So a plan is replayed from the start in the planner's own forward model before it
is accepted, and its poses are the replay's; a plan whose replay misses the goal is dropped and
the search goes on. Like PokeRRT it returns the first plan that reaches the goal (the fewest
pokes among the goal nodes found), with the poke counts the reconnections brought down; the
informed planner (`informed_pokerrt`) is the one that keeps refining after it.
"""
from __future__ import annotations

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.geometry import distance
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.models.poke_dataset import PokeDataset, load_or_generate
from poke_planner.planning.pokerrt import MIN_PROGRESS, PokeRRT
from poke_planner.planning.problem import PlanningStats, Termination
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tree import PokeTree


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
        if distance(pose, target, self.settings.yaw_weight) > self.settings.reconnect_tolerance \
                or not self.usable(start, action, pose, tree.nodes[parent].pokes == 0):
            return False
        tree.reconnect(node, parent, action, pose)
        return True

    def _proposal(self, start: PlanarPose, target: PlanarPose) -> PokeAction:
        """The data-set poke whose predicted landing from `start` is closest to `target`."""
        predicted = self.dataset.predict(start)
        yaw = np.angle(np.exp(1j * (predicted[:, 2] - target.yaw)))
        miss = np.hypot(predicted[:, 0] - target.x, predicted[:, 1] - target.y) ** 2 + \
            (self.settings.yaw_weight * yaw) ** 2
        return self.dataset.action(int(np.argmin(miss)), start, self.settings.d_extend,
                                   self.scenario.object.half_height)

    def reached(self, tree: PokeTree, node: int) -> bool:
        """In the goal region once the path to `node` is replayed from the start; the path's
        poses become the replay's. A path whose replay misses retires `node`."""
        if not super().reached(tree, node):
            return False
        path = tree.path_to(node)
        pose = tree.nodes[path[0]].pose
        for parent, child in zip(path, path[1:]):
            action = tree.nodes[child].action
            outcome = next(self.rollouts.outcomes([(pose, action)]))
            if not outcome.ok:
                tree.active[node] = False
                return False
            pose = outcome.final_pose
            tree.reconnect(child, parent, action, pose)
        if super().reached(tree, node):
            return True
        tree.active[node] = False
        return False
