"""Independent check of a plan: replay its pokes in a fresh world from the start."""
from __future__ import annotations

from poke_interfaces_py.domain import PokePlan
from poke_interfaces_py.scenario import GoalRegion, Scenario
from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.world import PokeWorld


def replay_plan(scenario: Scenario, plan: PokePlan, goal: GoalRegion) -> str | None:
    """None if every poke is usable and the object ends in `goal`, else what went wrong."""
    with PokeWorld(scenario) as world:
        simulator = PokeSimulator(world)
        pose = plan.start
        for index, action in enumerate(plan.actions, start=1):
            outcome = simulator.simulate(pose, action)
            if not outcome.ok:
                return f'poke {index}: {outcome.reason}'
            pose = outcome.final_pose
    if not goal.contains(pose):
        return f'the object ends at ({pose.x:.3f}, {pose.y:.3f}), outside the goal region'
    return None
