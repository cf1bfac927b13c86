"""Seeded plans in the scenarios the issue names, each checked by replay in a fresh world."""
import pytest

from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.plan_check import replay_plan
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit


@pytest.mark.parametrize('planner_name, scenario_name, seed', [
    # PokeRRT's S6 plan (11 pokes, towards the edge of the reach) takes it 25-120 s on two
    # cores depending on the machine, past any test budget on a slow one; the planner
    # benchmark measures it. Its search is the one it runs in S1-S5.
    *(('pokerrt', scenario, 0) for scenario in ('s1', 's3', 's5')),
    *(('informed_pokerrt', scenario, 0) for scenario in ('s1', 's3', 's5')),
    # Informed PokeRRT's S6 search is heavy-tailed over seeds: 66, 22, 16, 53 and 18 s for
    # seeds 0-4 on a slow 2-core machine.
    ('informed_pokerrt', 's6', 2),
    ('pokerrt_star', 's1', 0), ('pokerrt_star', 's3', 0),  # PokeRRT's search, reconnected
])
def test_seeded_plan_reaches_the_goal_when_replayed(scenario_name, planner_name, seed):
    scenario = load_scenario(scenario_name)
    planner = make_planner(planner_name, scenario, SimPropagator,
                           PlannerSettings(time_budget_s=120.0))
    try:
        problem = PlanningProblem.from_scenario(scenario)
        result = planner.solve(problem, seed=seed)
    finally:
        planner.close()
    assert result.succeeded, result.reason
    assert problem.goal.contains(result.plan.poses[-1])
    with SimPropagator(scenario) as fresh:
        assert replay_plan(fresh, result.plan, problem.goal) is None
