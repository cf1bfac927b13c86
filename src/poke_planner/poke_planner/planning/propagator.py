"""The planners' forward model: what a poke does from a resting pose (OMPL's StatePropagator).

The planning library only knows this protocol. `poke_sim_bridge.propagator.SimPropagator`
answers it with the PyBullet simulator; a learned or analytic model would be another class
with the same methods. Planners are given a `PropagatorFactory`, so that they can build the
forward model of their scenario, and of variants of it (the poke models are built on the
table without obstacles).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from poke_interfaces_py.domain import Action, PlanarPose, PokeAction
from poke_interfaces_py.outcome import Infeasibility, PokeOutcome
from poke_interfaces_py.scenario import Scenario


class Propagator(Protocol):
    def propagate(self, start: PlanarPose, action: Action) -> PokeOutcome:
        """Where the object comes to rest after `action` (a poke, a push or a pick-and-place)
        from `start`, and what went wrong."""

    def replay(self, start: PlanarPose, action: PokeAction) -> PokeOutcome:
        """Where the object comes to rest after the poke `action` from `start` as executed:
        followed through any contact with an obstacle, where `propagate` stops at the first
        (the outcome still says it touched one). What an executed poke is compared with."""

    def max_speed(self, start: PlanarPose, action: PokeAction) -> float | Infeasibility:
        """The fastest feasible speed of `action`'s strike from `start`, or why none is."""

    def set_object_dynamics(self, friction: float, mass: float) -> None:
        """Simulate the object with this friction and mass from now on (an estimate of the
        real one, or a sample of what it may be)."""

    def close(self) -> None:
        """Release what the model holds (a simulator world)."""


PropagatorFactory = Callable[[Scenario], Propagator]
"""Builds the forward model of a scenario."""
