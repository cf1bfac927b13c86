"""The planners' forward model: what a poke does from a resting pose (OMPL's StatePropagator).

`SimPropagator` asks the PyBullet simulator; a learned or analytic model would be another
class with the same `propagate` method.
"""
from __future__ import annotations

from typing import Protocol

from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.scenario import Scenario
from poke_sim_bridge.poke import PokeOutcome, PokeSettings, PokeSimulator
from poke_sim_bridge.world import PokeWorld


class Propagator(Protocol):
    def propagate(self, start: PlanarPose, action: PokeAction) -> PokeOutcome:
        """Where the object comes to rest after `action` from `start`, and what went wrong."""

    def max_speed(self, start: PlanarPose, action: PokeAction) -> float | str:
        """The fastest feasible speed of `action`'s strike from `start`, or why none is."""


class SimPropagator:
    """Simulates each poke in its own DIRECT PyBullet world of the scenario."""

    def __init__(self, scenario: Scenario, settings: PokeSettings = PokeSettings()) -> None:
        self.world = PokeWorld(scenario)
        self.simulator = PokeSimulator(self.world, settings)

    def propagate(self, start: PlanarPose, action: PokeAction) -> PokeOutcome:
        return self.simulator.simulate(start, action)

    def max_speed(self, start: PlanarPose, action: PokeAction) -> float | str:
        return self.simulator.max_speed(start, action)

    def close(self) -> None:
        self.world.close()
