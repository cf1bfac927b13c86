"""One run of the simulated arm and object tracker without ROS: what sim_bridge_node does
between two resets, for a closed loop that drives the simulator directly (the table benchmark).

A run draws its object's friction and mass and its friction field from the disturbance's run
generator (`draw_run`) and builds its world with both robots. A strike then goes as in
sim_bridge_node's `_execute`: the object's friction is the run's times the field's factor
where the object rests, the arm moves as the hardware would (`PokeSimulator.execute`: the
transfer, the approach, the strike, the lift and the slide, all in simulated time), and the
object is observed as the tracker reports it (`noisy_pose`). The tracker's latency plays no
part: every pose the loop observes is one the object rests at. A pick-and-place or a push
(the baselines' actions, which the nodes do not carry) goes the same way, its motions those
of `grasp.PickPlaceSimulator.execute` or `push.PushSimulator.execute`.
"""
from __future__ import annotations

from dataclasses import dataclass

from poke_interfaces_py.domain import Action, PickPlaceAction, PlanarPose, PokeAction, PushAction
from poke_interfaces_py.outcome import PokeOutcome
from poke_interfaces_py.scenario import ObjectSpec, Scenario
from poke_sim_bridge.disturbance import DisturbanceSettings, draw_run, generators, noisy_pose
from poke_sim_bridge.grasp import PickPlaceSimulator
from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.push import PushSimulator
from poke_sim_bridge.world import PokeWorld


@dataclass(frozen=True)
class ExecutedStrike:
    """What one strike did: the simulated outcome (its `sim_time` is the strike's simulated
    duration), the resting pose as the tracker reports it (None if the strike was refused or
    the object has no resting pose) and the object friction it was simulated with."""

    outcome: PokeOutcome
    observed: PlanarPose | None
    friction: float


class SimulatedRun:
    """The world of one run, with its disturbance drawn; strikes and observations."""

    def __init__(self, scenario: Scenario, disturbance: DisturbanceSettings) -> None:
        run_rng, self._pose_rng = generators(disturbance)
        drawn, self._field = draw_run(scenario, disturbance, run_rng)
        self.object: ObjectSpec = drawn.object
        self._disturbance = disturbance
        self.world = PokeWorld(drawn, robots='all')
        self._simulator = PokeSimulator(self.world)
        self._executors = {PokeAction: self._simulator, PushAction: PushSimulator(self._simulator),
                           PickPlaceAction: PickPlaceSimulator(self._simulator)}

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimulatedRun:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def observe(self) -> PlanarPose:
        """The object's pose as the tracker reports it now."""
        return noisy_pose(self.world.object_pose(), self._disturbance, self._pose_rng)

    def strike(self, action: Action) -> ExecutedStrike:
        """Execute `action` (a poke, a push or a pick-and-place) on the world as it is, the way
        sim_bridge_node does."""
        rest = self.world.object_pose()
        friction = self.object.friction * self._field.factor(rest.x, rest.y)
        self.world.set_object_dynamics(friction, self.object.mass)
        outcome = self._executors[type(action)].execute(action)
        observed = None if outcome.final_pose is None or outcome.infeasibility is not None \
            else noisy_pose(outcome.final_pose, self._disturbance, self._pose_rng)
        return ExecutedStrike(outcome, observed, friction)
