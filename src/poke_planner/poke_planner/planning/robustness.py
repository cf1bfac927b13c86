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
"""
from __future__ import annotations

import math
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
        """The samples around the estimate with this spread; none if there is no spread."""
        if uncertainty.friction_std == 0.0 and uncertainty.mass_std == 0.0:
            return []
        return [(max(MIN_SCALE * friction, friction + zf * uncertainty.friction_std),
                 max(MIN_SCALE * mass, mass + zm * uncertainty.mass_std))
                for zf, zm in zip(self.friction_z, self.mass_z)]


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
                 reach: float, goal_margin: float = 0.0, nominal_margin: bool = False) -> None:
        """`now`: samples for a plan's first poke; `later`: for the pokes after it. A sample
        counts as reaching the goal `goal_margin` inside its region (at most half of it);
        with `nominal_margin`, the nominal landing must too (without samples: the robust
        search's nominal fallback)."""
        self._rollouts, self._goal, self._samples = rollouts, goal, (now, later)
        self._target = GoalRegion(goal.position,
                                  goal.tolerance - min(goal_margin, goal.tolerance / 2.0))
        self._fraction, self._base, self._reach = fraction, base, reach
        self._nominal_target = self._target if nominal_margin else goal
        self._outcomes: dict[tuple[PlanarPose, Action, bool],
                             list[PlanarPose | None]] = {}
        self.checked_pokes = 0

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
        return not self._samples[not first] or \
            self._landed(start, action, first, self._target) >= self._fraction

    def keeps_within_reach(self, start: PlanarPose, action: Action, pose: PlanarPose,
                           first: bool) -> bool:
        """Whether the poke (the plan's `first` or a later one) leaves the object where a
        further poke can act (or in the goal) under enough of the samples; only poses near
        the edge of the reach are simulated."""
        if not self._samples[not first] or self._within(pose, self._reach - REACH_MARGIN):
            return True
        ends = self._sampled(start, action, first)
        kept = sum(end is not None and (self._within(end, self._reach)
                                         or self._goal.contains(end)) for end in ends)
        return kept >= self._fraction * len(ends)

    def success(self, start: PlanarPose, action: Action, first: bool) -> float:
        """Fraction of the samples in which the poke ends in the goal region (NaN without
        samples: not checked)."""
        if not self._samples[not first]:
            return math.nan
        return self._landed(start, action, first, self._goal)

    def _landed(self, start: PlanarPose, action: Action, first: bool,
                region: GoalRegion) -> float:
        """Fraction of the samples in which the poke ends in `region`."""
        ends = self._sampled(start, action, first)
        return sum(end is not None and region.contains(end) for end in ends) / len(ends)

    def _within(self, pose: PlanarPose, reach: float) -> bool:
        return math.hypot(pose.x - self._base[0], pose.y - self._base[1]) <= reach

    def _sampled(self, start: PlanarPose, action: Action,
                 first: bool) -> list[PlanarPose | None]:
        """The poke's resting pose under every sample (None where the object was lost)."""
        key = (start, action, first)
        if key not in self._outcomes:
            outcomes = self._rollouts.outcomes_under(start, action, self._samples[not first])
            self._outcomes[key] = [o.final_pose if o.ok else None for o in outcomes]
            self.checked_pokes += 1
        return self._outcomes[key]
