"""Informed PokeRRT: PokeRRT informed by a poke model, improving its plan's poke count.

It grows one tree of simulated resting poses, like PokeRRT, and after the first solution goes
on for up to `refine_time_fraction` of the time the search took to find it (at most
`refine_time_s`; less once the plan has as few pokes as the poke model predicts from the
start), returning the plan with the fewest pokes. What it adds:
- Δq proposals: the random-poke data set predicts q'_new = q_near ⊕ Δq for each of its pokes
  (a poke's displacement in the object's frame barely depends on where the object rests:
  3 mm median error on 10 cm pokes), the strike speed map and the hand clearance test say
  which of them the arm can make at q_near, and the goal distance field which slides stay
  clear of obstacles. The best `delta_q_proposals` predictions are re-simulated as edges;
  cone-filtered candidates (as in PokeRRT) are the fall-back when none is valid.
- choose-parent by poke count: for the goal sample, the node with the fewest pokes so far plus
  predicted pokes to go (one of its untried proposals, then the `PokesToGoMap` from where that
  lands): a best-first (A*-like) search whose successors are generated a few at a time, best
  predicted first, and every valid one joins the tree. For a uniform q_rand, among the nodes
  within r of it (r = mean displacement of random pokes) the one with the fewest pokes.
- aimed pokes: a goal-expansion poke that stops near the goal (within AIM_RADIUS goal
  tolerances) without reaching it, or reaches it farther than CENTRED tolerances from its
  centre, is struck again from the same node with its offset on the face and its speed
  corrected towards the goal's centre (`PokeAim`), up to `aim_attempts` times: the data
  set's pokes land on discrete spots around a node, near the edge of robot 1's reach few of
  them fall in the goal region, and one that lands at the region's edge leaves no room for
  what the model gets wrong. Of the plans with the fewest pokes, the one whose last poke
  lands closest to the centre is returned.
- rewiring by poke count: a new node makes every node within `rewire_radius_fraction` · r of
  it that needs more pokes inactive (and is dropped itself if such a node needs no more), and
  nodes that cannot beat the best plan even if every further poke went as far as the farthest
  random poke are never extended (branch and bound, with the obstacle-aware distance left).
Departure from the journal, on purpose: kinodynamic edges cannot be reconnected exactly, so
"rewiring" prunes dominated nodes instead of re-parenting them (the idea of SST's witnesses).
Pruning by position alone (the default) can prune the one pose aligned with a divider's
tunnel in favour of a misaligned one with fewer pokes: a search that fills its node limit
without a plan starts over, for the time left, pruning by position and yaw
(`retry_rewire_yaw_weight`). Pruning and retiring nodes after `max_extension_failures` can
also leave a tree with no node to extend while time remains; such a search starts over with
a new tree, up to `dead_tree_restarts` times (random restarts, against the search time's
heavy tail), unless nothing grew from the start at all; so does one that has run
`restart_after_s` without a plan, each new tree allowed twice as long as the last.
The plan returned never has more pokes than the tree's first solution (`initial_pokes`).
"""
from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PlanResult, PokeAction
from poke_interfaces_py.geometry import distance
from poke_interfaces_py.outcome import Infeasibility, PokeOutcome
from poke_interfaces_py.scenario import GoalRegion, Scenario
from poke_planner.planning.models.goal_distance import GoalDistanceField
from poke_planner.planning.models.poke_aim import PokeAim
from poke_planner.planning.models.poke_dataset import (
    PokeDataset, load_or_compute_speed_map, load_or_generate,
)
from poke_planner.planning.models.pokes_to_go import MapStopped, PokesToGoMap
from poke_planner.planning.models.strike_grid import StrikeGrid
from poke_planner.planning.models.strike_speed_map import RADII, StrikeSpeedMap
from poke_planner.planning.pokerrt import MIN_PROGRESS, PokeRRT
from poke_planner.planning.problem import (
    PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tree import PokeTree


KEPT_MODELS = 8
"""Objects whose data set and goal maps a planner keeps in memory besides the current one:
rebuilding the goal maps for an object it planned for a replan ago takes 1-2 s (S1)."""
AIM_RADIUS = 2.0
"""A poke from the goal expansion that stops within this many goal tolerances of the goal's
centre, without reaching the goal, is aimed again (`aim_attempts`)."""
CENTRED = 0.5
"""... and so is one that reaches the goal farther than this many tolerances from its centre:
S6's stack runs stranded boxes 6-10 cm from the centre of a 6 cm region, beyond reach, after
last pokes planned to land 2-5 cm from it."""


@dataclass
class _Proposals:
    """Every data-set poke predicted from one node, and which of them were simulated."""

    predicted: np.ndarray  # (n, 3) resting poses q_near ⊕ Δq
    left: np.ndarray  # distance left to the goal from each
    after: np.ndarray  # predicted pokes to go from each (0 inside the goal region)
    usable: np.ndarray  # reachable speed, slide clear of obstacles and table edges
    tried: np.ndarray

    def pokes_left(self) -> float:
        """1 + the fewest pokes to go after an untried usable proposal (inf if none is left)."""
        open_ = self.usable & ~self.tried
        return 1.0 + float(self.after[open_].min()) if open_.any() else math.inf


@dataclass
class _Search:
    """The state of one request's search."""

    problem: PlanningProblem
    termination: Termination
    tree: PokeTree
    goal_distance: GoalDistanceField
    pokes_to_go: PokesToGoMap
    rng: np.random.Generator
    stats: PlanningStats
    rewire_yaw_weight: float = 0.0
    goal_nodes: list[int] = field(default_factory=list)
    best: float = math.inf  # pokes of the best plan found so far
    proposals: dict[int, _Proposals] = field(default_factory=dict)


@dataclass(frozen=True)
class _ObjectModels:
    """What informed PokeRRT builds per object: its data set and the maps of the last goal."""

    dataset: PokeDataset | None
    goal_maps: tuple[GoalRegion, GoalDistanceField, PokesToGoMap] | None


class InformedPokeRRT(PokeRRT):
    name = 'informed_pokerrt'

    def __init__(self, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> None:
        super().__init__(scenario, propagators, settings)
        self._dataset: PokeDataset | None = None
        self._speed_map: StrikeSpeedMap | None = None
        self._goal_maps: tuple[GoalRegion, GoalDistanceField, PokesToGoMap] | None = None
        self._strike_grid: StrikeGrid | None = None
        self._poke_aim: PokeAim | None = None
        # The models of the last few objects planned for, by (friction, mass), most recent
        # last: the executor's estimate moves back and forth between neighbouring values.
        self._kept_models: OrderedDict[tuple[float, float], _ObjectModels] = OrderedDict()

    @property
    def dataset(self) -> PokeDataset:
        """The random-poke data set, loaded or generated on first use."""
        if self._dataset is None:
            self._dataset = load_or_generate(self.scenario, self.settings, self.rollouts)
        return self._dataset

    @property
    def poke_aim(self) -> PokeAim:
        """Aimed pokes from the current object's data set."""
        if self._poke_aim is None or self._poke_aim.dataset is not self.dataset:
            self._poke_aim = PokeAim(self.dataset, self.settings.d_extend,
                                     self.settings.corner_margin)
        return self._poke_aim

    @property
    def speed_map(self) -> StrikeSpeedMap:
        """Robot 1's strike speed limits, loaded or computed on first use."""
        if self._speed_map is None:
            self._speed_map = load_or_compute_speed_map(self.scenario, self.settings,
                                                        self.propagators)
        return self._speed_map

    @property
    def strike_grid(self) -> StrikeGrid:
        """Speed limits and hand clearance tabulated for the pokes-to-go map, on first use."""
        if self._strike_grid is None:
            self._strike_grid = StrikeGrid(self.scenario.table, self.scenario.static_boxes(),
                                           self.speed_map, self.settings.d_extend)
        return self._strike_grid

    def prepare(self) -> None:
        """Load (or, on a cold cache, simulate) the data set and the strike speed map, and
        tabulate the strike grid (everything but the goal's own maps); start the rollout
        workers."""
        self._dataset, self._strike_grid = self.dataset, self.strike_grid
        super().prepare()

    def poke_reach(self) -> float:
        """From the strike speed map: the farthest striking radius at which at least
        `reach_directions` of the strike directions are feasible, plus d_extend and half the
        object's shorter side (its nearest face). S1's box: 0.72 + 0.03 + 0.045 = 0.795 m,
        against a geometric reach of 0.93 m. Measured on S1's box: 2 of 12 face pokes feasible
        at 0.795 m, none at 0.815 m; stack runs left it at 0.854 and 0.880 m, and failed."""
        speeds = self.speed_map.speeds
        feasible = (speeds >= self.settings.speed_min).mean(axis=1) >= \
            self.settings.reach_directions
        if not feasible.any():
            return 0.0
        size = self.scenario.object.size
        return float(RADII[feasible].max()) + self.settings.d_extend + min(size[:2]) / 2.0

    def object_changed(self, previous: tuple[float, float]) -> None:
        """The data set and the goal maps describe the object's slides: those of the
        previous object are kept (up to KEPT_MODELS objects), and the new object's are
        taken from them if it was planned for lately, else built again on first use (the
        data set from the disk cache if it was ever built). The speed map and the strike
        grid describe the arm at the object's height, which stays."""
        kept = self._kept_models
        kept[previous] = _ObjectModels(self._dataset, self._goal_maps)
        kept.move_to_end(previous)
        while len(kept) > KEPT_MODELS:
            kept.popitem(last=False)
        current = kept.pop((self.scenario.object.friction, self.scenario.object.mass),
                           _ObjectModels(None, None))
        self._dataset, self._goal_maps = current.dataset, current.goal_maps

    def goal_maps(self, goal: GoalRegion, stop: Callable[[], bool] | None = None
                  ) -> tuple[GoalDistanceField, PokesToGoMap]:
        """The distance field and pokes-to-go map of `goal`, kept while requests ask for the
        same goal (building them takes one to two seconds; MapStopped once `stop()`)."""
        if self._goal_maps is None or self._goal_maps[0] != goal:
            field_ = GoalDistanceField(self.scenario, goal)
            pokes_to_go = PokesToGoMap(self.scenario.table, goal, field_, self.dataset,
                                       self.strike_grid, self.scenario.poking_robot.base,
                                       self.settings.d_extend, self.settings.speed_margin,
                                       stop)
            self._goal_maps = (goal, field_, pokes_to_go)
        return self._goal_maps[1], self._goal_maps[2]

    def _solve(self, problem: PlanningProblem, termination: Termination,
               rng: np.random.Generator) -> PlanningResult:
        stats = PlanningStats()
        try:
            field_, pokes_to_go = self.goal_maps(problem.goal, termination.out_of_time)
        except MapStopped:
            return PlanningResult(PlanResult.TIMEOUT, 'stopped while the goal maps were built',
                                  stats=stats)
        yaw_weight, dead_trees = self.settings.rewire_yaw_weight, 0
        patience = self.settings.restart_after_s or math.inf
        while True:
            search = _Search(problem, termination,
                             PokeTree(problem.start, self.settings.yaw_weight), field_,
                             pokes_to_go, rng, stats, rewire_yaw_weight=yaw_weight)
            searching = termination.elapsed()
            impatient = searching + patience
            self.improve(search, deadline=impatient, stop_at_goal=True)
            if search.goal_nodes or termination.out_of_time() or \
                    self.nominal_landings_from(search.tree):
                break  # a plan (or the nominal fallback's), or no time left
            if termination.elapsed() >= impatient:
                patience *= 2  # ran out of patience: a new tree, allowed twice as long
            elif termination.should_stop(len(search.tree)):  # the node limit
                if yaw_weight == self.settings.retry_rewire_yaw_weight:
                    break
                yaw_weight = self.settings.retry_rewire_yaw_weight
            elif len(search.tree) == 1 or dead_trees == self.settings.dead_tree_restarts:
                break  # nothing grows from the start itself, or no restart left
            else:
                dead_trees += 1  # the tree died: a new one, from the generator's next draws
            stats.restarts += 1
        if search.goal_nodes:
            search.stats.initial_pokes = int(search.best)
            start = problem.start
            predicted = float(pokes_to_go.pokes_to_go(start.x, start.y, start.yaw))
            found = termination.elapsed()
            refine = min(self.settings.refine_time_s,
                         self.settings.refine_time_fraction * (found - searching))
            self.improve(search, found + refine, stop_at_goal=False,
                         good_enough=predicted if math.isfinite(predicted) else 0.0)
        return self.result(search.tree, self.or_nominal_landing(
            search.tree, search.goal_nodes, problem, search.stats), problem, termination,
            search.stats)

    def improve(self, search: _Search, deadline: float, stop_at_goal: bool,
                good_enough: float = 0.0) -> None:
        """Grow the tree towards plans with fewer pokes than the best so far until `deadline`
        (or the first goal node, with `stop_at_goal`), or until the best plan has no more than
        `good_enough` pokes (like OMPL's cost threshold: the refinement stops at the poke
        model's prediction from the start, which search rarely beats)."""
        tree, termination, settings = search.tree, search.termination, self.settings
        goal_bias = settings.informed_goal_bias if stop_at_goal else settings.refine_goal_bias
        sampler = self.sampler(search.problem, search.rng, goal_bias)
        while (termination.elapsed() < deadline and search.best > good_enough
               and not termination.should_stop(len(tree))):
            search.stats.iterations += 1
            target, is_goal = sampler.sample()
            near = self.choose_parent(search, target, is_goal)
            if near is None:
                break  # no node can lead to a plan with fewer pokes
            if is_goal:
                added = self.expand_towards_goal(search, near)
            else:
                added = self.extend_towards(search, near, target)
            tree.record_extension(near, bool(added), self.settings.max_extension_failures)
            reached = [i for i in added if self.reached(tree, i)]
            if reached:
                search.goal_nodes += reached
                search.best = min(search.best, min(tree.nodes[i].pokes for i in reached))
                if stop_at_goal:
                    return

    def expand_towards_goal(self, search: _Search, near: int) -> list[int]:
        """Simulate the best untried proposals of node `near` (cone candidates towards the goal
        when it has none left); every valid result joins the tree. The nodes added."""
        proposals = self.proposals(search, near)
        open_ = np.flatnonzero(proposals.usable & ~proposals.tried)
        chosen = open_[np.lexsort((proposals.left[open_], proposals.after[open_]))]
        chosen = chosen[:self.settings.delta_q_proposals]
        proposals.tried[chosen] = True
        pose = search.tree.nodes[near].pose
        actions = self.dataset_pokes(pose, chosen)
        if not actions:
            goal = PlanarPose(*search.problem.goal.position, 0.0)
            actions = self.candidate_actions(pose, goal, search.rng)
        added = []
        outcomes = self.rollouts.outcomes([(pose, action) for action in actions])
        for action in actions:
            if search.termination.out_of_time():
                break
            outcome = next(outcomes)
            new = self.add_outcome(search, near, action, outcome)
            fresh = ([] if new is None else [new]) + self.aimed(search, near, action, outcome)
            added += fresh
            if any(self.reached(search.tree, i) for i in fresh):
                break
        return added

    def aimed(self, search: _Search, near: int, action: PokeAction,
              outcome: PokeOutcome) -> list[int]:
        """Up to `aim_attempts` pokes from node `near`, each `action` aimed again at the goal's
        centre from where the last one stopped (`PokeAim`), while they stop off centre
        (farther than CENTRED tolerances from it, within AIM_RADIUS) and closer every time;
        the nodes they added. The data set's pokes land on discrete spots around a node, and
        from near the edge of robot 1's reach (S6) the goal region rarely holds one."""
        goal, settings = search.problem.goal, self.settings
        start = search.tree.nodes[near].pose
        added: list[int] = []
        miss = math.inf
        for _ in range(settings.aim_attempts):
            if not outcome.ok or search.termination.out_of_time():
                break
            end = outcome.final_pose
            last_miss = math.dist((end.x, end.y), goal.position)
            if not CENTRED * goal.tolerance < last_miss <= min(miss, AIM_RADIUS * goal.tolerance):
                break
            miss = last_miss
            aimed = self.poke_aim.aim(start, action, end, goal.position)
            if aimed is None:
                break
            speed = min(max(aimed.speed, settings.speed_min), settings.speed_max)
            aimed = self.within_speed_limits(start, [dataclasses.replace(aimed, speed=speed)])
            if not aimed:
                break
            action = aimed[0]
            outcome = next(self.rollouts.outcomes([(start, action)]))
            new = self.add_outcome(search, near, action, outcome)
            if new is not None:
                added.append(new)
        return added

    def extend_towards(self, search: _Search, near: int, target: PlanarPose) -> list[int]:
        """PokeRRT's extension towards a uniform q_rand, trying the proposals predicted to land
        closest to it before cone candidates. The node added, if any."""
        proposals = self.proposals(search, near)
        pose = search.tree.nodes[near].pose
        gap = np.hypot(proposals.predicted[:, 0] - target.x, proposals.predicted[:, 1] - target.y)
        order = np.flatnonzero(proposals.usable)
        chosen = order[np.argsort(gap[order])][:self.settings.delta_q_proposals]
        weight = self.settings.yaw_weight
        for actions in (self.dataset_pokes(pose, chosen),
                        self.candidate_actions(pose, target, search.rng)):
            new = self.extend(search.tree, near, actions, lambda q: distance(q, target, weight),
                              search.problem, search.termination, search.stats)
            if new is not None:
                return [new] if self.keep(search, new) else []
        return []

    def add_outcome(self, search: _Search, near: int, action: PokeAction,
                    outcome: PokeOutcome) -> int | None:
        """Add the `outcome` of `action` from node `near` if it is valid and new."""
        start = search.tree.nodes[near].pose
        search.stats.count(outcome)
        if (not outcome.ok or outcome.final_pose.distance_to(start) < MIN_PROGRESS
                or not self.usable(start, action, outcome.final_pose,
                                   search.tree.nodes[near].pokes == 0)):
            return None
        new = search.tree.add(outcome.final_pose, near, action)
        return new if self.keep(search, new) else None

    def keep(self, search: _Search, new: int) -> bool:
        """Rewire around node `new`; False if it is dominated and was deactivated (a node in
        the goal region is always kept)."""
        radius = self.settings.rewire_radius_fraction * self.dataset.mean_displacement
        return (self.rewire(search.tree, new, radius, search.rewire_yaw_weight)
                or search.problem.goal.contains(search.tree.nodes[new].pose))

    def choose_parent(self, search: _Search, target: PlanarPose, is_goal: bool) -> int | None:
        """The node to extend towards `target` (see the module docstring), or None when no
        active node can still lead to a plan with fewer pokes than the best one."""
        tree, dataset = search.tree, self.dataset
        poses = tree.poses()
        pokes = tree.poke_counts()
        left = search.goal_distance.distance(poses[:, 0], poses[:, 1])
        lower_bound = pokes + np.maximum(1, np.ceil(left / (1.2 * dataset.max_displacement)))
        usable = tree.active[:len(tree)] & (lower_bound < search.best)
        if not usable.any():
            return None
        candidates = np.flatnonzero(usable)
        if is_goal:
            score = pokes[candidates] + np.array([self.proposals(search, int(i)).pokes_left()
                                                  for i in candidates])
            return int(candidates[np.lexsort((left[candidates], score))[0]])
        distances = tree.distances(target, position_only=True)[candidates]
        near = distances <= dataset.mean_displacement
        if near.any():
            close = candidates[near]
            return int(close[np.lexsort((distances[near], pokes[close]))[0]])
        return int(candidates[np.argmin(distances)])

    def proposals(self, search: _Search, node: int) -> _Proposals:
        """Every data-set poke applied at node `node`, predicted once per node."""
        if node not in search.proposals:
            pose, dataset, settings = search.tree.nodes[node].pose, self.dataset, self.settings
            predicted = dataset.predict(pose)
            striking_x, striking_y, direction = dataset.strikes(pose, settings.d_extend)
            limit = self.speed_map.max_speed(striking_x, striking_y, direction)
            usable = (dataset.rows[:, 1] <= (1.0 - settings.speed_margin) * limit) & \
                ~self.hand_clearance.blocked(striking_x, striking_y, direction) & \
                search.goal_distance.slide_is_clear(pose.x, pose.y, predicted[:, 0] - pose.x,
                                                    predicted[:, 1] - pose.y)
            goal = search.problem.goal
            in_goal = np.hypot(predicted[:, 0] - goal.position[0],
                               predicted[:, 1] - goal.position[1]) <= goal.tolerance
            after = np.where(in_goal, 0.0, search.pokes_to_go.pokes_to_go(*predicted.T))
            search.proposals[node] = _Proposals(
                predicted, search.goal_distance.distance(predicted[:, 0], predicted[:, 1]),
                after, usable, np.zeros(len(predicted), dtype=bool))
        return search.proposals[node]

    def dataset_pokes(self, pose: PlanarPose, rows: np.ndarray) -> list[PokeAction]:
        """The data set's pokes `rows` applied to the object at `pose`, each at most
        `speed_margin` below the arm's exact limit there: the map only predicts the limit, and
        the executor needs the margin when it re-anchors a poke to the observed pose. A poke
        the map let through too fast is slowed down to the margin (it slides a little less
        than predicted, and is simulated anyway)."""
        settings, height = self.settings, self.scenario.object.half_height
        return self.within_speed_limits(pose, [self.dataset.action(int(row), pose,
                                                                   settings.d_extend, height)
                                               for row in rows])

    def within_speed_limits(self, pose: PlanarPose,
                            candidates: list[PokeAction]) -> list[PokeAction]:
        """`candidates` from `pose` that the arm can make with `speed_margin` to spare, those
        a little too fast slowed down to it (see `dataset_pokes`)."""
        settings = self.settings
        limits = self.rollouts.max_speeds([(pose, action) for action in candidates])
        actions = []
        for action, limit in zip(candidates, limits):
            if isinstance(limit, Infeasibility):
                continue
            top = (1.0 - settings.speed_margin) * limit
            if action.speed > top >= settings.speed_min:
                action = dataclasses.replace(action, speed=top)
            if action.speed <= top:
                actions.append(action)
        return actions

    @staticmethod
    def rewire(tree: PokeTree, new: int, radius: float, yaw_weight: float) -> bool:
        """Deactivate the nodes within `radius` of node `new` that need more pokes than it;
        if one of them needs no more pokes, deactivate `new` instead. False if `new` lost.
        Distance counts yaw (`yaw_weight`, modulo a half turn): a box at the same place but
        turned is not the same state, since its faces decide where it can be struck to."""
        node = tree.nodes[new]
        close = tree.box_distances(node.pose, yaw_weight) <= radius
        close[new] = False
        pokes = tree.poke_counts()
        active = tree.active[:len(tree)]
        if (close & active & (pokes <= node.pokes)).any():
            tree.active[new] = False
            return False
        active &= ~(close & (pokes > node.pokes))
        return True
