"""Independent check of a plan: replay its pokes from the start in a forward model of its own."""
from __future__ import annotations

from poke_interfaces_py.domain import PokePlan
from poke_interfaces_py.scenario import GoalRegion
from poke_planner.planning.propagator import Propagator


def replay_plan(propagator: Propagator, plan: PokePlan, goal: GoalRegion) -> str | None:
    """None if every poke is usable and the object ends in `goal`, else what went wrong.

    Pass a propagator the planner never used (a fresh simulator world), so that the check
    does not share its state.
    """
    pose = plan.start
    for index, action in enumerate(plan.actions, start=1):
        outcome = propagator.propagate(pose, action)
        if not outcome.ok:
            return f'poke {index}: {outcome.reason}'
        pose = outcome.final_pose
    if not goal.contains(pose):
        return f'the object ends at ({pose.x:.3f}, {pose.y:.3f}), outside the goal region'
    return None
