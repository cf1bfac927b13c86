"""Pokes that hold when the object is not quite the one planned for.

The planner plans for the object's estimated friction and mass, but the estimate has a
spread. `OutcomeCheck` re-simulates the pokes that decide a plan's outcome under K samples
of the object drawn from that spread (the same K for a whole request: common random
numbers, so two pokes are compared under the same objects):
- a poke that lands in the goal region counts as reaching it only if it does so in at least
  `robust_fraction` of the samples (the plan's `predicted_success` is that fraction for its
  last poke);
- a poke that leaves the object near or beyond robot 1's reach is kept only if, in at least
  that fraction of the samples, the object stays where a poke can still move it or lands in
  the goal region: otherwise a slightly slipperier object ends beyond reach, short of the
  goal, where nothing can be done (S6's failure mode).
With K = 0 (or no spread) every check is the nominal one and costs nothing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction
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


def dynamics_samples(friction: float, mass: float, uncertainty: ObjectUncertainty, count: int,
                     rng: np.random.Generator) -> list[Dynamics]:
    """`count` (friction, mass) drawn around the estimate, truncated to ±TRUNCATION sigma; none
    if there is no spread to sample."""
    if count == 0 or (uncertainty.friction_std == 0.0 and uncertainty.mass_std == 0.0):
        return []
    return [(_truncated(rng, friction, uncertainty.friction_std),
             _truncated(rng, mass, uncertainty.mass_std)) for _ in range(count)]


def _truncated(rng: np.random.Generator, mean: float, sigma: float) -> float:
    low = max(MIN_SCALE * mean, mean - TRUNCATION * sigma)
    high = mean + TRUNCATION * sigma
    while True:
        value = float(rng.normal(mean, sigma))
        if low <= value <= high:
            return value


class OutcomeCheck:
    """One request's robustness checks (see the module docstring)."""

    def __init__(self, rollouts: Rollouts, goal: GoalRegion, samples: list[Dynamics],
                 fraction: float, base: tuple[float, float], reach: float) -> None:
        self._rollouts, self._goal, self._samples = rollouts, goal, samples
        self._fraction, self._base, self._reach = fraction, base, reach
        self._outcomes: dict[tuple[PlanarPose, PokeAction], list[PlanarPose | None]] = {}
        self.checked_pokes = 0

    def reaches_goal(self, start: PlanarPose, action: PokeAction, pose: PlanarPose) -> bool:
        """Whether the poke `action` from `start`, nominally resting at `pose`, counts as
        reaching the goal region."""
        if not self._goal.contains(pose):
            return False
        return not self._samples or self.success(start, action) >= self._fraction

    def keeps_within_reach(self, start: PlanarPose, action: PokeAction,
                           pose: PlanarPose) -> bool:
        """Whether the poke leaves the object where a further poke can act (or in the goal)
        under enough of the samples; only poses near the edge of the reach are simulated."""
        if not self._samples or self._within(pose, self._reach - REACH_MARGIN):
            return True
        ends = self._sampled(start, action)
        kept = sum(end is not None and (self._within(end, self._reach)
                                         or self._goal.contains(end)) for end in ends)
        return kept >= self._fraction * len(ends)

    def success(self, start: PlanarPose, action: PokeAction) -> float:
        """Fraction of the samples in which the poke ends in the goal region (NaN without
        samples: not checked)."""
        if not self._samples:
            return math.nan
        ends = self._sampled(start, action)
        return sum(end is not None and self._goal.contains(end) for end in ends) / len(ends)

    def _within(self, pose: PlanarPose, reach: float) -> bool:
        return math.hypot(pose.x - self._base[0], pose.y - self._base[1]) <= reach

    def _sampled(self, start: PlanarPose, action: PokeAction) -> list[PlanarPose | None]:
        """The poke's resting pose under every sample (None where the object was lost)."""
        key = (start, action)
        if key not in self._outcomes:
            outcomes = self._rollouts.outcomes_under(start, action, self._samples)
            self._outcomes[key] = [o.final_pose if o.ok else None for o in outcomes]
            self.checked_pokes += 1
        return self._outcomes[key]
