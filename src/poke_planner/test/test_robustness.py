"""Robustness checks of the planners' decisive pokes (poke_planner.planning.robustness)."""
import math

import numpy as np
import pytest

from poke_interfaces_py.domain import PlanarPose, PlanResult
from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.outcome import Infeasibility
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import Planner, make_planner
from poke_planner.planning.pokerrt import PokeRRT
from poke_planner.planning.problem import PlanningProblem, PlanningResult
from poke_planner.planning.robustness import (
    TRUNCATION, ObjectSamples, ObjectUncertainty, OutcomeCheck, learnt,
)
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

S1 = load_scenario('s1')
NOMINAL = S1.object
SPREAD = ObjectUncertainty(0.15 * NOMINAL.friction, 0.15 * NOMINAL.mass)


def test_samples_are_seeded_within_their_truncation_and_absent_without_spread():
    draws = ObjectSamples.draw(50, np.random.default_rng(3))
    assert draws == ObjectSamples.draw(50, np.random.default_rng(3))
    spread = ObjectUncertainty(0.045, 0.015)
    first = draws.around(0.3, 0.1, spread)
    assert all(abs(f - 0.3) <= TRUNCATION * spread.friction_std + 1e-12
               and abs(m - 0.1) <= TRUNCATION * spread.mass_std + 1e-12 for f, m in first)
    assert len({f for f, _ in first}) == 50
    # The same objects under a narrower spread: every sample moves towards the estimate.
    narrow = draws.around(0.3, 0.1, learnt(0.3, 0.1, spread, 0.05))
    assert all(abs(n[0] - 0.3) <= abs(w[0] - 0.3) + 1e-12 for n, w in zip(narrow, first))
    assert ObjectSamples.draw(0, np.random.default_rng(3)).around(0.3, 0.1, spread) == []
    assert draws.around(0.3, 0.1, ObjectUncertainty()) == []


@pytest.fixture(scope='module')
def rollouts():
    rollouts = Rollouts(SimPropagator, S1)
    yield rollouts
    rollouts.close()


@pytest.fixture(scope='module')
def poke(rollouts):
    """A 0.7 m/s poke from S1's start, where it lands, 16 objects of a 15 % spread, the base."""
    start = NOMINAL.start
    action = face_poke(start, NOMINAL.size, 2, 0.7, 0.03, NOMINAL.half_height)
    landing = next(rollouts.outcomes([(start, action)])).final_pose
    samples = ObjectSamples.draw(16, np.random.default_rng(0)).around(NOMINAL.friction,
                                                                      NOMINAL.mass, SPREAD)
    return start, action, landing, samples, (S1.poking_robot.base[0], S1.poking_robot.base[1])


def test_a_landing_at_the_edge_of_the_goal_region_is_not_robust_one_in_its_middle_is(rollouts,
                                                                                     poke):
    start, action, landing, samples, base = poke

    def check(goal: GoalRegion) -> OutcomeCheck:
        return OutcomeCheck(rollouts, goal, samples, [], 0.9, base, reach=0.9)

    middle = check(GoalRegion((landing.x, landing.y), 0.05))
    assert middle.reaches_goal(start, action, landing, first=True)
    assert middle.success(start, action, first=True) >= 0.9
    # 4.5 cm short of the landing along the slide: nominally inside, but a slipperier box
    # slides out of the far side.
    edge_goal = GoalRegion((landing.x - 0.045, landing.y), 0.05)
    edge = check(edge_goal)
    assert edge_goal.contains(landing)
    assert edge.success(start, action, first=True) < 0.9
    assert not edge.reaches_goal(start, action, landing, first=True)
    assert edge.checked_pokes == 1
    # Kept for the nominal fallback: it lands in the region nominally.
    assert edge.nominal_landings == {(start, action): landing}
    assert middle.nominal_landings == {}
    # The same poke after others: no samples of the learnt spread given, so nominal.
    assert edge.reaches_goal(start, action, landing, first=False)
    assert math.isnan(edge.success(start, action, first=False)) and edge.checked_pokes == 1


def test_the_goal_margin_wants_the_samples_that_far_inside_the_region(rollouts, poke):
    start, action, landing, samples, base = poke
    # Every sample lands within the region (the check without margin passes), but not all
    # of them 2 cm inside it.
    goal = GoalRegion((landing.x - 0.02, landing.y), 0.05)

    def reaches(margin: float) -> bool:
        check = OutcomeCheck(rollouts, goal, samples, [], 0.9, base, 0.9, goal_margin=margin)
        return check.reaches_goal(start, action, landing, first=True)
    assert reaches(0.0)
    assert not reaches(0.025)
    check = OutcomeCheck(rollouts, goal, samples, [], 0.9, base, 0.9, goal_margin=0.025)
    assert check.success(start, action, first=True) >= 0.9  # reported against the region


def test_a_poke_that_may_leave_the_object_beyond_reach_is_a_dead_end(rollouts, poke):
    start, action, landing, samples, base = poke
    landed = math.hypot(landing.x - base[0], landing.y - base[1])
    far_goal = GoalRegion((0.2, -0.4), 0.05)

    def keeps(reach: float, first: bool = True) -> bool:
        check = OutcomeCheck(rollouts, far_goal, samples, [], 0.9, base, reach)
        return check.keeps_within_reach(start, action, landing, first)
    # The reach's edge 1 cm past the nominal landing: slipperier boxes slide beyond it.
    assert not keeps(landed + 0.01)
    assert keeps(landed + 0.20)  # far inside: not even simulated
    assert keeps(landed + 0.01, first=False)  # a later poke: no samples of the learnt spread


def test_samples_come_lowest_and_highest_friction_first():
    samples = ObjectSamples.draw(8, np.random.default_rng(5)).around(0.3, 0.1, SPREAD)
    frictions = [f for f, _ in samples]
    assert frictions[:2] == [min(frictions), max(frictions)]
    assert sorted(frictions) == sorted(
        f for f, _ in ObjectSamples.draw(8, np.random.default_rng(5)).around(0.3, 0.1, SPREAD))


class CountingRollouts:
    """The rollouts, counting the object samples simulated."""

    def __init__(self, rollouts: Rollouts) -> None:
        self.rollouts, self.workers, self.simulated = rollouts, rollouts.workers, 0

    def outcomes_under(self, start, action, samples):
        self.simulated += len(samples)
        return self.rollouts.outcomes_under(start, action, samples)


def test_a_check_simulates_only_the_samples_its_verdict_needs(rollouts, poke):
    start, action, landing, samples, base = poke
    landed = math.hypot(landing.x - base[0], landing.y - base[1])
    far_goal = GoalRegion((0.2, -0.4), 0.05)

    def check(goal: GoalRegion, reach: float, bracket: bool) -> tuple[OutcomeCheck,
                                                                       CountingRollouts]:
        counting = CountingRollouts(rollouts)
        return OutcomeCheck(counting, goal, samples, [], 1.0, base, reach,
                            bracket=bracket), counting
    # Every sample must pass (robust_fraction 1). The reach's edge 3 cm past the nominal
    # landing, which every sample stays short of (the slipperiest by 1 cm): with the
    # bracket, the two extremes decide; without it, all 16 samples are simulated to pass.
    for bracket, simulated in ((True, 2), (False, len(samples))):
        reach_check, counting = check(far_goal, landed + 0.03, bracket)
        assert reach_check.keeps_within_reach(start, action, landing, first=True)
        assert counting.simulated == simulated
    # A goal at the edge of the landings: the slipperiest sample misses and decides it.
    goal_check, counting = check(GoalRegion((landing.x - 0.045, landing.y), 0.05), 0.9,
                                 bracket=True)
    assert not goal_check.reaches_goal(start, action, landing, first=True)
    assert counting.simulated == 1
    # The predicted success needs every sample, and reuses the one simulated.
    assert goal_check.success(start, action, first=True) < 1.0
    assert counting.simulated == len(samples)


def solved_under_spread(planner: Planner) -> PlanningResult:
    """S1's problem, planned for the nominal object under SPREAD (seed 0); closes `planner`."""
    try:
        planner.set_object_dynamics(NOMINAL.friction, NOMINAL.mass, SPREAD)
        return planner.solve(PlanningProblem.from_scenario(S1), seed=0)
    finally:
        planner.close()


@pytest.mark.parametrize('name', ['pokerrt', 'informed_pokerrt'])
def test_a_robust_plan_lands_in_the_goal_under_most_samples(name):
    settings = PlannerSettings(time_budget_s=60.0, robust_samples=8)
    result = solved_under_spread(make_planner(name, S1, SimPropagator, settings))
    assert result.succeeded, result.reason
    assert result.stats.predicted_success >= 0.9
    assert result.stats.robustness_pokes >= 1


def test_informed_pokerrts_poking_reach_ends_where_the_arm_stops_reaching_the_object():
    planner = make_planner('informed_pokerrt', S1, SimPropagator)
    try:
        reach = planner.poke_reach()
        assert reach < planner.reach  # the geometric reach is far too optimistic

        def feasible_face_pokes(distance: float) -> int:
            pose = PlanarPose(distance, 0.0, 0.0)
            pokes = [face_poke(pose, NOMINAL.size, face, 0.5, 0.03, NOMINAL.half_height, offset)
                     for face in range(4) for offset in (-0.02, 0.0, 0.02)]
            limits = planner.rollouts.max_speeds([(pose, poke) for poke in pokes])
            return sum(not isinstance(limit, Infeasibility) and limit >= 0.3
                       for limit in limits)
        assert feasible_face_pokes(reach + 0.02) == 0
        assert feasible_face_pokes(reach - 0.10) >= 6
    finally:
        planner.close()


def test_informed_pokerrt_keeps_the_models_of_an_object_it_planned_for_lately():
    """The executor's estimate moves between neighbouring values: going back to an object
    planned for a request ago reuses its data set and goal maps instead of rebuilding them."""
    planner = make_planner('informed_pokerrt', S1, SimPropagator)
    try:
        goal = PlanningProblem.from_scenario(S1).goal
        dataset, maps = planner.dataset, planner.goal_maps(goal)
        planner.set_object_dynamics(0.9 * NOMINAL.friction, NOMINAL.mass)
        assert planner.scenario.object.friction == pytest.approx(0.9 * NOMINAL.friction)
        planner.set_object_dynamics(NOMINAL.friction, NOMINAL.mass)
        assert planner.dataset is dataset
        assert all(a is b for a, b in zip(planner.goal_maps(goal), maps))
    finally:
        planner.close()


class _NothingHoldsUnderSamples(PokeRRT):
    """PokeRRT, except that no plan passes a robustness check with samples."""

    def _solve(self, problem, termination, rng):
        if not self.outcome_check.is_nominal:
            return PlanningResult(PlanResult.NO_PLAN, 'no plan holds under the samples')
        return super()._solve(problem, termination, rng)


def test_when_no_plan_holds_under_the_samples_the_nominal_plan_is_returned_and_marked():
    result = solved_under_spread(_NothingHoldsUnderSamples(
        S1, SimPropagator, PlannerSettings(time_budget_s=60.0, robust_samples=8)))
    assert result.succeeded, result.reason
    assert result.stats.nominal_fallback
    assert 0.0 <= result.stats.predicted_success <= 1.0  # still judged under the samples


class _CountingSearches(PokeRRT):
    """PokeRRT, counting its searches (`_solve` calls)."""

    searches = 0

    def _solve(self, problem, termination, rng):
        self.searches += 1
        return super()._solve(problem, termination, rng)


def test_the_nominal_fallback_takes_its_plan_from_the_robust_searchs_tree():
    # A spread of three times the friction, for the last poke too: none lands in the goal
    # under every sample (they slide from a tenth to seven times as far as the nominal
    # object), but the robust search's tree holds pokes that land in it nominally, the
    # goal margin inside.
    margin = 0.01
    planner = _CountingSearches(S1, SimPropagator, PlannerSettings(
        time_budget_s=60.0, robust_samples=8, robust_time_s=5.0, robust_goal_margin=margin,
        robust_learnt_spread=3.0))
    try:
        planner.set_object_dynamics(NOMINAL.friction, NOMINAL.mass,
                                    ObjectUncertainty(3.0 * NOMINAL.friction, 0.0))
        result = planner.solve(PlanningProblem.from_scenario(S1), seed=0)
    finally:
        planner.close()
    assert result.succeeded, result.reason
    assert result.stats.nominal_fallback and planner.searches == 1
    assert result.stats.predicted_success < 1.0
    landing = result.plan.poses[-1]
    assert math.dist((landing.x, landing.y), S1.goal.position) <= S1.goal.tolerance - margin


def test_a_robust_search_out_of_its_time_falls_back_to_the_nominal_plan_within_the_budget():
    # robust_time_s 0: the robust search stops at once; the nominal one has the budget left,
    # and its last poke still lands the goal margin inside the goal region.
    margin = 0.025
    result = solved_under_spread(make_planner('pokerrt', S1, SimPropagator, PlannerSettings(
        time_budget_s=60.0, robust_samples=8, robust_time_s=0.0, robust_goal_margin=margin)))
    assert result.succeeded, result.reason
    assert result.stats.nominal_fallback
    assert result.stats.planning_time_s < 60.0
    goal = S1.goal
    landing = result.plan.poses[-1]
    assert math.dist((landing.x, landing.y), goal.position) <= goal.tolerance - margin
