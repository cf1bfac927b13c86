"""Pokes that hold when the object is not quite the one planned for.

The planner plans for the object's estimated friction and mass, but the estimate has a
spread. `OutcomeCheck` re-simulates the pokes that decide a plan's outcome under K samples
of the object drawn from that spread (the same K for a whole request: common random
numbers, so two pokes are compared under the same objects):
- a poke that lands in the goal region counts as reaching it only if it lands at least
  `goal_margin` inside it in at least `robust_fraction` of the samples (the plan's
  `predicted_success` is the fraction that lands in the region itself, for its last poke):
  what the samples leave out (tracker noise, friction that varies over the table, the
  estimate's own error) then still leaves the object in the region. A last poke that
  comes after others is checked under the spread the executor will have left by then, at
  most `learnt_spread` of the estimate (it learns the object from every poke: within about
  5 % after two), not under today's: planned under a prior of +-30 %, no last poke into
  S6's goal beyond the reach would ever pass;
- a poke that leaves the object near or beyond robot 1's poking reach is kept only if, in
  at least that fraction of the samples (of the learnt spread, for a poke after others),
  the object stays where a poke can still move it or lands in the goal region: otherwise a
  slightly slipperier object ends beyond reach, short of the goal, where nothing can be
  done (S6's failure mode, and S1's and S2's, whose goals lie at the edge of the reach).
With K = 0 (or no spread) every check is the nominal one and costs nothing.

A check keeps the pokes it turned down that land `goal_margin` inside the goal region
nominally (`nominal_landings`): when the robust search ends without a plan, the planner's
nominal fallback takes the best of them from the tree it grew, instead of searching again
from scratch for the nominal object.

A check simulates the samples a batch at a time (one per rollout worker), the lowest and the
highest friction first, and stops once its verdict cannot change: at robust_fraction 0.9 of
8, a single sample that misses decides it. Most goal checks fail (308 of 344 measured on S1
and three generated scenes, K = 8, spreads of 30 % and 5 %), so they cost one or two
simulations instead of K. Most reach checks pass (276 of 388) and would need all K: with
`bracket`, a reach check that needs every sample passes once the lowest and the highest
friction do, since a slide's length follows the friction and the reach is a disc, so the
samples between stop between those two. The two gave the verdict of all eight in 386 of the
388 (and in 344 of the 344 goal checks, but a plan's last poke is what its predicted success
is, so the goal check stays exact: in S1 a PokeRRT plan that passed on the two landed in the
goal under 6 of 8).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import Action, PlanarPose
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.planning.rollouts import Dynamics, Rollouts

TRUNCATION = 2.0
"""Samples stay within this many standard deviations of the estimate."""

MIN_SCALE = 0.1
"""Smallest factor of the estimate a sampled friction or mass may be."""

REACH_MARGIN = 0.05
"""Poses closer than this (m) to the edge of robot 1's reach get the reach check."""


@dataclass(frozen=True)
class ObjectUncertainty:
    """Standard deviations of the object's friction and mass (absolute) around the estimate."""

    friction_std: float = 0.0
    mass_std: float = 0.0


@dataclass(frozen=True)
class ObjectSamples:
    """K standard-normal draws (truncated to ±TRUNCATION) per dynamic quantity: objects are
    these draws scaled by a spread, so that samples of two spreads are the same objects."""

    friction_z: tuple[float, ...] = ()
    mass_z: tuple[float, ...] = ()

    @classmethod
    def draw(cls, count: int, rng: np.random.Generator) -> ObjectSamples:
        return cls(tuple(_truncated_unit(rng) for _ in range(count)),
                   tuple(_truncated_unit(rng) for _ in range(count)))

    def around(self, friction: float, mass: float,
               uncertainty: ObjectUncertainty) -> list[Dynamics]:
        """The samples around the estimate with this spread, the lowest and the highest
        friction first (the likeliest to fail a check: a slide's length follows the
        friction); none if there is no spread."""
        if uncertainty.friction_std == 0.0 and uncertainty.mass_std == 0.0:
            return []
        draws = sorted(zip(self.friction_z, self.mass_z))
        draws = draws[:1] + draws[-1:] + draws[1:-1] if len(draws) > 1 else draws
        return [(max(MIN_SCALE * friction, friction + zf * uncertainty.friction_std),
                 max(MIN_SCALE * mass, mass + zm * uncertainty.mass_std))
                for zf, zm in draws]


def _truncated_unit(rng: np.random.Generator) -> float:
    while True:
        value = float(rng.standard_normal())
        if abs(value) <= TRUNCATION:
            return value


def learnt(friction: float, mass: float, uncertainty: ObjectUncertainty,
           spread: float) -> ObjectUncertainty:
    """`uncertainty`, but at most `spread` of the estimate (what learning will leave)."""
    return ObjectUncertainty(min(uncertainty.friction_std, spread * friction),
                             min(uncertainty.mass_std, spread * mass))


class OutcomeCheck:
    """One request's robustness checks (see the module docstring)."""

    def __init__(self, rollouts: Rollouts, goal: GoalRegion, now: list[Dynamics],
                 later: list[Dynamics], fraction: float, base: tuple[float, float],
                 reach: float, goal_margin: float = 0.0, nominal_margin: bool = False,
                 bracket: bool = False) -> None:
        """`now`: samples for a plan's first poke; `later`: for the pokes after it (each as
        `ObjectSamples.around` orders them). A sample counts as reaching the goal
        `goal_margin` inside its region (at most half of it); with `nominal_margin`, the
        nominal landing must too (without samples: the robust search's nominal fallback).
        `bracket`: the reach check's shortcut (see the module docstring)."""
        self._rollouts, self._goal, self._samples = rollouts, goal, (now, later)
        self._target = GoalRegion(goal.position,
                                  goal.tolerance - min(goal_margin, goal.tolerance / 2.0))
        self._fraction, self._base, self._reach = fraction, base, reach
        self._bracket = bracket
        self._nominal_target = self._target if nominal_margin else goal
        self._outcomes: dict[tuple[PlanarPose, Action, bool],
                             list[PlanarPose | None]] = {}
        self.checked_pokes = 0
        # (start, action) -> resting pose of each poke turned down that lands nominally in
        # the goal region, goal_margin inside it (a valid pose: `usable` checks that first).
        self.nominal_landings: dict[tuple[PlanarPose, Action], PlanarPose] = {}

    @property
    def goal(self) -> GoalRegion:
        """The request's goal region."""
        return self._goal

    @property
    def is_nominal(self) -> bool:
        """True if nothing is checked: no samples (robust_samples 0, or no spread)."""
        return not any(self._samples)

    def reaches_goal(self, start: PlanarPose, action: Action, pose: PlanarPose,
                     first: bool) -> bool:
        """Whether the poke `action` from `start` (the plan's `first` poke or a later one),
        nominally resting at `pose`, counts as reaching the goal region."""
        if not self._nominal_target.contains(pose):
            return False
        return not self._samples[not first] or self._kept(
            start, action, pose, self._holds(start, action, first, lambda end: end is not None
                                             and self._target.contains(end), bracket=False))

    def keeps_within_reach(self, start: PlanarPose, action: Action, pose: PlanarPose,
                           first: bool) -> bool:
        """Whether the poke (the plan's `first` or a later one) leaves the object where a
        further poke can act (or in the goal) under enough of the samples; only poses near
        the edge of the reach are simulated."""
        if not self._samples[not first] or self._within(pose, self._reach - REACH_MARGIN):
            return True
        return self._kept(start, action, pose, self._holds(
            start, action, first, lambda end: end is not None and (
                self._within(end, self._reach) or self._goal.contains(end)), self._bracket))

    def _kept(self, start: PlanarPose, action: Action, pose: PlanarPose, holds: bool) -> bool:
        """`holds`, after keeping a poke turned down in `nominal_landings` if it lands in
        the goal region nominally."""
        if not holds and self._target.contains(pose):
            self.nominal_landings[start, action] = pose
        return holds

    def success(self, start: PlanarPose, action: Action, first: bool) -> float:
        """Fraction of the samples in which the poke ends in the goal region (NaN without
        samples: not checked)."""
        samples = self._samples[not first]
        if not samples:
            return math.nan
        ends = self._sampled(start, action, first, len(samples))
        return sum(end is not None and self._goal.contains(end) for end in ends) / len(ends)

    def _within(self, pose: PlanarPose, reach: float) -> bool:
        return math.hypot(pose.x - self._base[0], pose.y - self._base[1]) <= reach

    def _holds(self, start: PlanarPose, action: Action, first: bool,
               accepts: Callable[[PlanarPose | None], bool], bracket: bool) -> bool:
        """Whether the poke's resting pose `accepts` in at least `robust_fraction` of the
        samples, simulating only as many as that takes (see the module docstring)."""
        considered = len(self._samples[not first])
        needed = math.ceil(self._fraction * considered - 1e-9)
        if bracket and needed == considered:
            considered = needed = min(2, considered)  # the lowest and highest friction
        accepted = rejected = 0
        while accepted < needed and rejected <= considered - needed:
            ends = self._sampled(start, action, first, accepted + rejected + 1)
            for end in ends[accepted + rejected:considered]:
                if accepts(end):
                    accepted += 1
                else:
                    rejected += 1
        return accepted >= needed

    def _sampled(self, start: PlanarPose, action: Action, first: bool,
                 count: int) -> list[PlanarPose | None]:
        """The poke's resting poses (None where the object was lost) under at least the
        first `count` samples: more simulated, a batch of one per rollout worker at a time,
        if fewer are known."""
        key = (start, action, first)
        if key not in self._outcomes:
            self._outcomes[key] = []
            self.checked_pokes += 1
        ends, samples = self._outcomes[key], self._samples[not first]
        while len(ends) < count:
            batch = samples[len(ends):max(count, len(ends) + self._rollouts.workers)]
            ends += [o.final_pose if o.ok else None
                     for o in self._rollouts.outcomes_under(start, action, batch)]
        return ends
