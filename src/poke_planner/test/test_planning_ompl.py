"""OMPL's control planners behind the planner interface, on the real simulator: S1 plans that
replay into the goal, seeded repeatability (seed 0 too), the time budget and node limit as
answers, PokeRRT's poke parameterisation, and the registry without the optional extra."""
import json
import math
import subprocess
import sys

import pytest

from poke_interfaces_py.domain import PlanarPose, PlanResult
from poke_interfaces_py.geometry import contour_point
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner, planner_names
from poke_planner.planning.actions import speed_range
from poke_planner.planning.plan_check import replay_plan
from poke_planner.planning.problem import PlanningProblem, Termination
from poke_planner.tools import planner_benchmark
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

OMPL_PLANNERS = ('ompl_rrt', 'ompl_kpiece1', 'ompl_est')
S1 = load_scenario('s1')


@pytest.fixture(scope='module', params=OMPL_PLANNERS)
def planner(request):
    planner = make_planner(request.param, S1, SimPropagator)
    yield planner
    planner.close()


@pytest.fixture(scope='module')
def solved(planner):
    """The planner's S1 plan with seed 0 (about a hundred simulated pokes for each)."""
    return planner.solve(PlanningProblem.from_scenario(S1), Termination(30.0, 5000), seed=0)


def test_the_registry_lists_ompls_planners():
    assert set(OMPL_PLANNERS) < set(planner_names())


def test_each_solves_s1_with_a_plan_that_replays_into_the_goal(solved):
    assert solved.succeeded, solved.reason
    plan, goal = solved.plan, S1.goal
    assert plan.start == S1.object.start and goal.contains(plan.poses[-1])
    with SimPropagator(S1) as fresh:
        assert replay_plan(fresh, plan, goal) is None
    graph = solved.graph
    assert [graph.poses[node] for node in graph.path] == list(plan.poses)
    assert all(graph.parents[child] == parent
               for parent, child in zip(graph.path, graph.path[1:]))
    assert solved.stats.num_nodes == len(graph.poses) >= plan.num_pokes + 1


def test_the_same_seed_gives_the_same_plan_seed_0_included(planner, solved):
    again = planner.solve(PlanningProblem.from_scenario(S1), Termination(30.0, 5000), seed=0)
    assert again.plan == solved.plan
    assert again.stats.simulated_pokes == solved.stats.simulated_pokes


def test_another_seed_grows_another_tree(planner):
    # The node limit stops both searches after the same number of valid pokes.
    problem = PlanningProblem.from_scenario(S1, tolerance=0.001)
    trees = [planner.solve(problem, Termination(30.0, 6), seed=seed).graph.poses
             for seed in (1, 1, 2)]
    assert trees[0] == trees[1] != trees[2]


def test_the_time_budget_ends_a_search_with_timeout(planner):
    problem = PlanningProblem.from_scenario(S1, tolerance=0.001)  # practically unreachable
    result = planner.solve(problem, Termination(1.0, 10_000), seed=3)
    assert result.status is PlanResult.TIMEOUT and 'time budget' in result.reason
    assert result.plan is None and result.stats.planning_time_s < 1.0 + 0.3


def test_the_node_limit_ends_a_search_with_no_plan(planner):
    problem = PlanningProblem.from_scenario(S1, tolerance=0.001)
    result = planner.solve(problem, Termination(30.0, 4), seed=3)
    assert result.status is PlanResult.NO_PLAN and 'node limit of 4 nodes' in result.reason


def test_an_invalid_start_is_refused_before_ompl_is_asked(planner):
    problem = PlanningProblem(S1, PlanarPose(2.0, 0.0, 0.0), S1.goal)
    result = planner.solve(problem)
    assert result.status is PlanResult.INVALID_START and 'not fully on the table' in result.reason


def test_a_control_stands_for_pokerrts_poke_at_that_contour_point_and_speed_fraction():
    planner = make_planner('ompl_rrt', S1, SimPropagator)
    try:
        pose, size, settings = S1.object.start, S1.object.size, planner.settings
        arc = size[0] + 1.5 * size[1]  # the middle of the -x face: robot 1's side
        slowest, fastest = (planner.poke_for(pose, arc, fraction) for fraction in (0.0, 1.0))
        point, normal, _ = contour_point(pose, size, arc)
        assert slowest.contact_point == point and slowest.normal == normal
        assert slowest.direction == (-normal[0], -normal[1])
        assert math.dist(slowest.striking_point, point) == pytest.approx(settings.d_extend)
        limit = planner.rollouts.max_speeds([(pose, slowest)])[0]
        assert (slowest.speed, fastest.speed) == pytest.approx(speed_range(limit, settings))
        assert planner.poke_for(pose, 0.0, 0.5) is None  # a corner
    finally:
        planner.close()


_WITHOUT_OMPL = '''
import json, sys
sys.modules['ompl'] = None  # as if the extra were not installed
from poke_interfaces_py.scenario_loader import load_scenario
from poke_interfaces_py.settings import SettingError
from poke_planner.planning import make_planner, planner_names
try:
    make_planner('ompl_rrt', load_scenario('s1'), None)
except SettingError as exc:  # PlannerUnavailable: planner_node cannot start with it
    print(json.dumps([list(planner_names()), str(exc)]))
'''


def test_without_the_extra_the_planners_are_listed_and_asking_for_one_says_what_to_install():
    done = subprocess.run([sys.executable, '-c', _WITHOUT_OMPL], capture_output=True,
                          text=True, timeout=60, check=True)
    names, reason = json.loads(done.stdout)
    assert names == list(planner_names())
    assert reason == ("planner 'ompl_rrt' needs the optional OMPL extra (ompl==2.0.1), which "
                      'is not installed: pip install -r requirements-ompl.txt -c constraints.txt')


def test_the_planner_benchmark_refuses_an_unknown_planner_before_it_starts(tmp_path, capsys):
    with pytest.raises(SystemExit):
        planner_benchmark.main(['--planners', 'pokerrt,ompl_sst', '--csv',
                                str(tmp_path / 'planner.csv')])
    assert "unknown planner 'ompl_sst'" in capsys.readouterr().err
    assert not (tmp_path / 'planner.csv').exists()
