"""The planning graph: a tree of resting poses joined by pokes, with nearest-neighbour queries."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import Action, PlanarPose, PokePlan
from poke_interfaces_py.geometry import carry_pose, distances_to, reanchor
from poke_planner.planning.problem import GraphSnapshot


@dataclass
class Node:
    """A resting pose reached by `action` from node `parent` (-1 for the root)."""

    pose: PlanarPose
    parent: int
    action: Action | None
    pokes: int  # number of pokes from the root


class PokeTree:
    """Nodes in insertion order; poses kept in numpy arrays for vectorised distance queries."""

    def __init__(self, root: PlanarPose, yaw_weight: float, capacity: int = 1024) -> None:
        self.yaw_weight = yaw_weight
        self.nodes: list[Node] = []
        self._xyz = np.empty((capacity, 3))
        self.active = np.zeros(capacity, dtype=bool)  # False: pruned from parent selection
        self.failures = np.zeros(capacity, dtype=int)  # consecutive failed extensions
        self.goal_failed = np.zeros(capacity, dtype=bool)  # an extension towards the goal failed
        self._pokes = np.zeros(capacity, dtype=int)
        self.add(root, -1, None)

    def __len__(self) -> int:
        return len(self.nodes)

    def add(self, pose: PlanarPose, parent: int, action: Action | None) -> int:
        index = len(self.nodes)
        if index == len(self._xyz):
            self._xyz = np.concatenate([self._xyz, np.empty_like(self._xyz)])
            self.active = np.concatenate([self.active, np.zeros_like(self.active)])
            self.failures = np.concatenate([self.failures, np.zeros_like(self.failures)])
            self.goal_failed = np.concatenate([self.goal_failed, np.zeros_like(self.goal_failed)])
            self._pokes = np.concatenate([self._pokes, np.zeros_like(self._pokes)])
        pokes = 0 if parent < 0 else self.nodes[parent].pokes + 1
        self.nodes.append(Node(pose, parent, action, pokes))
        self._xyz[index] = (pose.x, pose.y, pose.yaw)
        self._pokes[index] = pokes
        self.active[index] = True
        return index

    def poses(self) -> np.ndarray:
        """(x, y, yaw) of every node, shape (n, 3); a view, not a copy."""
        return self._xyz[:len(self.nodes)]

    def poke_counts(self) -> np.ndarray:
        """Pokes from the root to every node, shape (n,); a view, not a copy."""
        return self._pokes[:len(self.nodes)]

    def distances(self, target: PlanarPose, position_only: bool = False) -> np.ndarray:
        """Distance from every node to `target` (weighted SE(2), or planar position only)."""
        xyz = self._xyz[:len(self.nodes)]
        weight = 0.0 if position_only else self.yaw_weight
        return distances_to(xyz[:, 0], xyz[:, 1], xyz[:, 2], target, weight)

    def box_distances(self, target: PlanarPose, yaw_weight: float) -> np.ndarray:
        """Distance from every node to `target` with yaw weighted by `yaw_weight` and taken
        modulo a half turn: the object is a box, the same shape turned by pi."""
        xyz = self._xyz[:len(self.nodes)]
        return distances_to(xyz[:, 0], xyz[:, 1], xyz[:, 2], target, yaw_weight, math.pi)

    def nearest(self, target: PlanarPose, position_only: bool = False,
                towards_goal: bool = False) -> int | None:
        """Index of the nearest active node, for the goal sample (`towards_goal`) one whose
        extension towards the goal never failed; None when there is none."""
        usable = self.active[:len(self.nodes)]
        if towards_goal:
            usable = usable & ~self.goal_failed[:len(self.nodes)]
        if not usable.any():
            return None
        d = np.where(usable, self.distances(target, position_only), np.inf)
        return int(np.argmin(d))

    def record_extension(self, index: int, succeeded: bool, max_failures: int,
                         towards_goal: bool = False) -> None:
        """Count consecutive failed extensions of node `index`; retire it after `max_failures`.

        A node pressed against a wall, or whose every poke drops the object, would otherwise
        be the nearest node for many samples and waste their simulations. The root is the
        only way out of a tight start (just past S5's divider, say): it gets four times the
        tries.

        A node whose extension towards the goal fails is not offered to the goal sample
        again. The nearest node to the goal is the frontier of the tree, and in S6 that is
        where the arm can no longer strike towards the goal: without this, every goal sample
        would retry it until it retired, and the nodes just behind it, from which a strike
        can still reach the goal, would never get their turn.
        """
        if towards_goal and not succeeded:
            self.goal_failed[index] = True
        self.failures[index] = 0 if succeeded else self.failures[index] + 1
        if self.failures[index] >= max_failures * (4 if index == 0 else 1):
            self.active[index] = False

    def reconnect(self, index: int, parent: int, action: Action, pose: PlanarPose) -> None:
        """Node `index` is reached from node `parent` by `action` and rests at `pose` from now
        on. Its subtree moves with it: each later poke is re-anchored to the moved pose and its
        resting pose carried rigidly (a prediction the caller replays before trusting it),
        and every poke count below it follows the new parent's."""
        children: dict[int, list[int]] = {}
        for i, node in enumerate(self.nodes):
            children.setdefault(node.parent, []).append(i)
        old = self.nodes[index].pose
        self._set(index, pose, parent, action)
        stack = [(child, old) for child in children.get(index, [])]
        while stack:
            child, parent_was = stack.pop()
            node, parent_now = self.nodes[child], self.nodes[self.nodes[child].parent].pose
            was = node.pose
            self._set(child, carry_pose(was, parent_was, parent_now), node.parent,
                      reanchor(node.action, parent_was, parent_now))
            stack += [(grandchild, was) for grandchild in children.get(child, [])]

    def _set(self, index: int, pose: PlanarPose, parent: int, action: Action) -> None:
        pokes = self.nodes[parent].pokes + 1
        self.nodes[index] = Node(pose, parent, action, pokes)
        self._xyz[index] = (pose.x, pose.y, pose.yaw)
        self._pokes[index] = pokes

    def path_to(self, index: int) -> list[int]:
        """Node indices from the root to `index`."""
        path = []
        while index >= 0:
            path.append(index)
            index = self.nodes[index].parent
        return path[::-1]

    def plan_to(self, index: int) -> PokePlan:
        path = self.path_to(index)
        return PokePlan(actions=tuple(self.nodes[i].action for i in path[1:]),
                        poses=tuple(self.nodes[i].pose for i in path))

    def snapshot(self, path: list[int] | None = None) -> GraphSnapshot:
        return GraphSnapshot(tuple(n.pose for n in self.nodes),
                             tuple(n.parent for n in self.nodes), tuple(path or ()))


def fewest_pokes(tree: PokeTree, goal_nodes: list[int], centre: tuple[float, float]) -> int:
    """The goal node reached with the fewest pokes; of those, the one resting closest to the
    goal region's `centre` (the most room for what the model leaves out), then the earliest."""
    return min(goal_nodes, key=lambda i: (tree.nodes[i].pokes,
                                          math.dist(tree.nodes[i].pose.position(), centre), i))
