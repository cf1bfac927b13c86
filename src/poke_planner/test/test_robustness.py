"""Robustness checks of the planners' decisive pokes (poke_planner.planning.robustness)."""
import math

import numpy as np
import pytest

from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.robustness import (
    TRUNCATION, ObjectUncertainty, OutcomeCheck, dynamics_samples,
)
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

S1 = load_scenario('s1')
NOMINAL = S1.object
SPREAD = ObjectUncertainty(0.15 * NOMINAL.friction, 0.15 * NOMINAL.mass)


def test_samples_are_seeded_within_their_truncation_and_absent_without_spread():
    first = dynamics_samples(0.3, 0.1, SPREAD, 50, np.random.default_rng(3))
    assert first == dynamics_samples(0.3, 0.1, SPREAD, 50, np.random.default_rng(3))
    assert all(abs(f - 0.3) <= TRUNCATION * SPREAD.friction_std + 1e-12
               and abs(m - 0.1) <= TRUNCATION * SPREAD.mass_std + 1e-12 for f, m in first)
    assert len({f for f, _ in first}) == 50
    assert dynamics_samples(0.3, 0.1, SPREAD, 0, np.random.default_rng(3)) == []
    assert dynamics_samples(0.3, 0.1, ObjectUncertainty(), 8, np.random.default_rng(3)) == []


@pytest.fixture(scope='module')
def rollouts():
    rollouts = Rollouts(SimPropagator, S1)
    yield rollouts
    rollouts.close()


def test_a_landing_at_the_edge_of_the_goal_region_is_not_robust_one_in_its_middle_is(rollouts):
    start = NOMINAL.start
    action = face_poke(start, NOMINAL.size, 2, 0.7, 0.03, NOMINAL.half_height)
    landing = next(rollouts.outcomes([(start, action)])).final_pose
    samples = dynamics_samples(NOMINAL.friction, NOMINAL.mass, SPREAD, 16,
                               np.random.default_rng(0))
    base = (S1.poking_robot.base[0], S1.poking_robot.base[1])

    def check(goal: GoalRegion) -> OutcomeCheck:
        return OutcomeCheck(rollouts, goal, samples, 0.9, base, reach=0.9)

    middle = check(GoalRegion((landing.x, landing.y), 0.05))
    assert middle.reaches_goal(start, action, landing) and middle.success(start, action) >= 0.9
    # 4.5 cm short of the landing along the slide: nominally inside, but a slipperier box
    # slides out of the far side.
    edge_goal = GoalRegion((landing.x - 0.045, landing.y), 0.05)
    edge = check(edge_goal)
    assert edge_goal.contains(landing)
    assert edge.success(start, action) < 0.9 and not edge.reaches_goal(start, action, landing)
    assert edge.checked_pokes == 1
    nominal = OutcomeCheck(rollouts, edge_goal, [], 0.9, base, reach=0.9)
    assert nominal.reaches_goal(start, action, landing)
    assert math.isnan(nominal.success(start, action)) and nominal.checked_pokes == 0


@pytest.mark.parametrize('name', ['pokerrt', 'pokerrt_star'])
def test_a_robust_plan_lands_in_the_goal_under_most_samples(name):
    settings = PlannerSettings(time_budget_s=60.0, robust_samples=8)
    planner = make_planner(name, S1, SimPropagator, settings)
    try:
        planner.set_object_dynamics(NOMINAL.friction, NOMINAL.mass, SPREAD)
        result = planner.solve(PlanningProblem.from_scenario(S1), seed=0)
    finally:
        planner.close()
    assert result.succeeded, result.reason
    assert result.stats.predicted_success >= 0.9
    assert result.stats.robustness_pokes >= 1
