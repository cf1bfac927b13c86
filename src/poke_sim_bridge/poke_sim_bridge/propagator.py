"""The simulator as the planners' forward model (`poke_planner.planning.propagator.Propagator`):
pokes by `PokeSimulator`, pushes by `PushSimulator`, pick-and-places by `PickPlaceSimulator`,
in one world."""
from __future__ import annotations

from poke_interfaces_py.domain import Action, PickPlaceAction, PlanarPose, PokeAction, PushAction
from poke_interfaces_py.outcome import Infeasibility, PokeOutcome
from poke_interfaces_py.scenario import Scenario
from poke_sim_bridge.grasp import PickPlaceSimulator
from poke_sim_bridge.poke import PokeSettings, PokeSimulator
from poke_sim_bridge.push import PushSimulator
from poke_sim_bridge.world import PokeWorld


class SimPropagator:
    """Simulates each poke, push or pick-and-place in its own DIRECT PyBullet world of the
    scenario."""

    def __init__(self, scenario: Scenario, settings: PokeSettings = PokeSettings()) -> None:
        self.world = PokeWorld(scenario)
        self.simulator = PokeSimulator(self.world, settings)
        self.pick_place = PickPlaceSimulator(self.simulator)
        self.pusher = PushSimulator(self.simulator)
        self._simulators = {PokeAction: self.simulator, PushAction: self.pusher,
                            PickPlaceAction: self.pick_place}

    def propagate(self, start: PlanarPose, action: Action) -> PokeOutcome:
        return self._simulators[type(action)].simulate(start, action)

    def replay(self, start: PlanarPose, action: PokeAction) -> PokeOutcome:
        return self.simulator.simulate(start, action, follow_contacts=True)

    def max_speed(self, start: PlanarPose, action: PokeAction) -> float | Infeasibility:
        return self.simulator.max_speed(start, action)

    def set_object_dynamics(self, friction: float, mass: float) -> None:
        self.world.set_object_dynamics(friction, mass)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimPropagator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
