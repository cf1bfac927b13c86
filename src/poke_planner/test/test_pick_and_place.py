"""The pick-and-place baseline planner: one grasp-carry-place into the goal region where the
paper's succeeds (S1, S2, S3, S5), replayed in a fresh world; refused with the reason where
the paper's fails (S4: too wide; S6: the goal out of reach)."""
import math

import pytest

from poke_interfaces_py.domain import PickPlaceAction, PlanarPose, PlanResult
from poke_interfaces_py.geometry import regrasp
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.plan_check import replay_plan
from poke_planner.planning.problem import PlanningProblem
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit


def plan(scenario_name: str):
    scenario = load_scenario(scenario_name)
    planner = make_planner('pick_and_place', scenario, SimPropagator)
    try:
        problem = PlanningProblem.from_scenario(scenario)
        return scenario, problem, planner.solve(problem, seed=0), planner.lift_height()
    finally:
        planner.close()


@pytest.mark.parametrize('scenario_name', ['s1', 's2', 's3', 's5'])
def test_one_pick_and_place_takes_the_box_into_the_goal_region(scenario_name):
    scenario, problem, result, lift = plan(scenario_name)
    assert result.succeeded, result.reason
    assert result.plan.num_pokes == 1 and result.plan.start == problem.start
    action = result.plan.actions[0]
    assert isinstance(action, PickPlaceAction) and action.grasp_pose == problem.start
    assert problem.goal.contains(action.place_pose)
    assert problem.goal.contains(result.plan.poses[-1])
    # Carried above every obstacle: S5's divider is 15 cm tall.
    tops = [box.base_z + box.size[2] for box in scenario.static_boxes()]
    assert lift >= max(tops, default=0.0) + 0.02
    with SimPropagator(scenario) as fresh:
        assert replay_plan(fresh, result.plan, problem.goal) is None


def test_the_same_problem_gives_the_same_plan():
    first, again = plan('s1')[2], plan('s1')[2]
    assert first.plan == again.plan


def test_the_wide_box_of_s4_has_no_grasp():
    _, _, result, _ = plan('s4')
    assert result.status is PlanResult.NO_PLAN and result.plan is None
    assert 'no predefined grasp' in result.reason and 'too wide' in result.reason
    assert result.stats.simulated_pokes == 0  # refused before anything moved


def test_the_goal_of_s6_is_out_of_reach():
    _, _, result, _ = plan('s6')
    assert result.status is PlanResult.INVALID_GOAL and result.plan is None
    assert "out of robot 1's reach" in result.reason
    assert result.stats.simulated_pokes == 0


def test_a_regrasp_follows_the_object_and_keeps_the_place():
    planned = PlanarPose(0.40, -0.05, 0.0)
    action = PickPlaceAction(planned, math.pi / 2.0, PlanarPose(0.78, 0.10, 0.3), 0.1)
    observed = PlanarPose(0.41, -0.04, 0.2)
    moved = regrasp(action, observed)
    assert moved.grasp_pose == observed
    assert moved.grasp_yaw == pytest.approx(action.grasp_yaw + 0.2)  # the same side grasped
    assert moved.place_pose == action.place_pose and moved.lift_height == action.lift_height
    assert moved.place_hand_yaw == pytest.approx(action.place_hand_yaw)

