"""The push baseline (`planning.push.TwoLevelPush`, the Two-Level Push Planner): its S1 plan
is quasi-static pushes that reach the goal when replayed in a fresh world; a goal beyond the
reach plus what a push moves the object is refused at once, where a poke may still get there
(planner_node's refusal of the planner: test_planner_node)."""
import time

import pytest

from poke_interfaces_py.domain import PlanResult, PushAction
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.plan_check import replay_plan
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.push import TwoLevelPush
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit


def test_the_s1_plan_is_pushes_that_reach_the_goal_when_replayed_in_a_fresh_world():
    scenario = load_scenario('s1')
    planner = make_planner('push', scenario, SimPropagator, PlannerSettings(time_budget_s=60.0))
    problem = PlanningProblem.from_scenario(scenario)
    try:
        result = planner.solve(problem, seed=0)
    finally:
        planner.close()
    assert result.succeeded, result.reason
    sampling = TwoLevelPush.sampling
    assert all(isinstance(action, PushAction) for action in result.plan.actions)
    assert all(action.speed == sampling.speed
               and sampling.min_distance <= action.distance <= sampling.max_distance
               for action in result.plan.actions)
    # The start is 0.43 m from the goal, and no push moves the object more than its
    # distance and the hand's lead.
    assert result.plan.num_pokes >= 0.43 / (sampling.max_distance + 0.025)
    with SimPropagator(scenario) as fresh:
        assert replay_plan(fresh, result.plan, problem.goal) is None


def test_a_goal_beyond_the_reach_plus_a_push_is_refused_at_once_where_a_poke_may_go():
    s6 = load_scenario('s6')
    # 0.97 m from robot 1 at its nearest: beyond the reach (0.93 m: a contour point within
    # the arm's 0.85 m) and the hand's lead, within a poke's slide.
    beyond = PlanningProblem(s6, s6.object.start, GoalRegion((1.00, 0.0), 0.03))
    push = make_planner('push', s6, SimPropagator)
    poke = make_planner('pokerrt', s6, SimPropagator)
    try:
        began = time.monotonic()
        result = push.solve(beyond, seed=0)
        assert time.monotonic() - began < 1.0
        assert result.status is PlanResult.INVALID_GOAL
        assert 'farther than any push can move the object' in result.reason
        assert result.stats.simulated_pokes == 0
        assert poke.check_problem(beyond) is None
        # S6's own goal region is not beyond a push: its near edge is 0.86 m from robot 1,
        # which a push along the table's centre line to the edge of the arm's reach gets
        # the box 1 cm into (README, Planners).
        assert push.check_problem(PlanningProblem.from_scenario(s6)) is None
    finally:
        push.close()
        poke.close()

