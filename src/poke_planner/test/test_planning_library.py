"""Unit tests of the planning library's pieces: geometry, graph, termination, determinism."""
import math

import numpy as np
import pytest

from poke_interfaces_py.domain import PlanarPose, PlanResult
from poke_interfaces_py.geometry import carry_pose, distance, face_poke, make_poke
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.actions import candidate_contacts, in_cone, sample_speeds
from poke_planner.planning.informed_pokerrt import CENTRED, InformedPokeRRT, _Search
from poke_planner.planning.problem import (
    PlanningProblem, PlanningResult, PlanningStats, Termination,
)
from poke_planner.planning.sampling import ConfigurationSampler
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tree import PokeTree, fewest_pokes
from poke_planner.planning.validity import PoseValidity
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

SIZE = (0.09, 0.14, 0.05)


def test_in_cone_accepts_the_axis_and_rejects_beyond_the_half_angle():
    apex, axis = (0.0, 0.0), (1.0, 0.0)
    assert in_cone((1.0, 0.0), apex, axis, math.radians(30))
    assert in_cone((1.0, math.tan(math.radians(29))), apex, axis, math.radians(30))
    assert not in_cone((1.0, math.tan(math.radians(31))), apex, axis, math.radians(30))
    assert not in_cone((-1.0, 0.0), apex, axis, math.radians(30))


def test_candidate_contacts_lie_on_the_far_side_from_the_target_away_from_corners():
    pose, target = PlanarPose(0.5, 0.0, 0.3), PlanarPose(0.9, 0.2, 0.0)
    settings = PlannerSettings(contour_samples=400)
    contacts = candidate_contacts(pose, target, SIZE, settings, np.random.default_rng(1))
    assert contacts
    away = np.array([pose.x - target.x, pose.y - target.y])
    away /= np.linalg.norm(away)
    for point, normal in contacts:
        offset = np.array(point) - np.array(pose.position())
        assert offset @ away / np.linalg.norm(offset) >= math.cos(settings.cone_half_angle) - 1e-9
        assert np.dot(normal, away) > 0.0  # the strike (-normal) drives towards the target
        corners = PoseValidity(load_scenario('s1')).scenario.object.footprint(pose)
        assert min(math.dist(point, c) for c in corners) >= settings.corner_margin - 1e-9


def test_striking_point_is_d_extend_out_along_the_normal_and_strike_points_inwards():
    action = make_poke((0.4, 0.1), (0.0, -1.0), 0.5, 0.03, 0.025)
    assert action.striking_point == pytest.approx((0.4, 0.07))
    assert action.direction == (0.0, 1.0)
    assert action.direction_yaw == pytest.approx(math.pi / 2)


def test_speeds_stay_within_the_feasible_range_and_include_the_fastest():
    settings = PlannerSettings(speeds_per_point=5)
    speeds = sample_speeds(0.62, settings, np.random.default_rng(0))
    assert len(speeds) == 5
    assert speeds[0] == pytest.approx(0.62 * (1 - settings.speed_margin))
    assert all(settings.speed_min <= v <= 0.62 for v in speeds)
    assert sample_speeds(0.2, settings, np.random.default_rng(0)) == []
    assert max(sample_speeds(3.0, settings, np.random.default_rng(0))) == settings.speed_max


def test_uniform_samples_lie_on_the_table_within_reach_and_goal_samples_on_the_goal():
    scenario = load_scenario('s6')
    sampler = ConfigurationSampler(scenario.table, scenario.goal, 0.3, 0.05,
                                   np.random.default_rng(0), (0.0, 0.0), 0.93)
    samples = [sampler.sample() for _ in range(2000)]
    uniform = [q for q, is_goal in samples if not is_goal]
    goal = [q for q, is_goal in samples if is_goal]
    assert 0.25 < len(goal) / len(samples) < 0.35
    assert all((q.x, q.y) == scenario.goal.position for q in goal)
    assert all(math.hypot(q.x, q.y) <= 0.93 and scenario.table.contains(q.x, q.y, 0.05)
               for q in uniform)
    assert max(q.x for q in uniform) > 0.85  # the whole reach is covered, not a part


def test_nearest_uses_the_weighted_se2_distance_and_skips_inactive_nodes():
    tree = PokeTree(PlanarPose(0.0, 0.0, 0.0), yaw_weight=0.1)
    a = tree.add(PlanarPose(0.10, 0.0, math.pi), 0, None)
    b = tree.add(PlanarPose(0.12, 0.0, 0.0), 0, None)
    target = PlanarPose(0.10, 0.0, 0.0)
    assert tree.nearest(target) == b  # a is closer in position but half a turn away
    assert tree.nearest(target, position_only=True) == a
    assert distance(tree.nodes[a].pose, target, 0.1) == pytest.approx(0.1 * math.pi)
    tree.active[b] = False
    assert tree.nearest(target) == 0  # root, 0.1 away; a is 0.1 * pi away in SE(2)
    assert tree.nearest(target, position_only=True) == a
    tree.active[:3] = False
    assert tree.nearest(target) is None


def test_a_node_that_failed_towards_the_goal_is_not_offered_to_the_goal_sample_again():
    tree = PokeTree(PlanarPose(0.0, 0.0, 0.0), yaw_weight=0.1)
    frontier = tree.add(PlanarPose(0.5, 0.0, 0.0), 0, None)
    behind = tree.add(PlanarPose(0.4, 0.1, 0.0), 0, None)
    goal = PlanarPose(0.6, 0.0, 0.0)
    assert tree.nearest(goal, position_only=True, towards_goal=True) == frontier
    tree.record_extension(frontier, False, max_failures=8, towards_goal=True)
    assert tree.nearest(goal, position_only=True, towards_goal=True) == behind
    assert tree.nearest(goal, position_only=True) == frontier  # still extends elsewhere
    tree.record_extension(behind, False, max_failures=8)  # a failure towards another target
    assert tree.nearest(goal, position_only=True, towards_goal=True) == behind
    tree.record_extension(behind, False, max_failures=8, towards_goal=True)
    tree.record_extension(0, False, max_failures=8, towards_goal=True)
    assert tree.nearest(goal, position_only=True, towards_goal=True) is None
    assert tree.active[:len(tree)].all()


def test_path_extraction_picks_the_goal_node_with_fewest_pokes():
    tree = PokeTree(PlanarPose(0.0, 0.0, 0.0), yaw_weight=0.1)
    chain = 0
    for k in range(3):
        chain = tree.add(PlanarPose(0.1 * (k + 1), 0.0, 0.0), chain, None)
    shortcut = tree.add(PlanarPose(0.3, 0.01, 0.0), 1, None)
    assert fewest_pokes(tree, [chain, shortcut], (0.3, 0.0)) == shortcut
    assert tree.path_to(shortcut) == [0, 1, shortcut]


def test_of_the_plans_with_fewest_pokes_the_most_centred_landing_is_chosen():
    tree = PokeTree(PlanarPose(0.0, 0.0, 0.0), yaw_weight=0.1)
    edge = tree.add(PlanarPose(0.25, 0.0, 0.0), 0, None)
    centred = tree.add(PlanarPose(0.29, 0.01, 0.0), 0, None)
    farther = tree.add(PlanarPose(0.30, 0.0, 0.0), edge, None)
    assert fewest_pokes(tree, [edge, farther, centred], (0.3, 0.0)) == centred


def test_informed_pokerrt_aims_a_poke_that_reaches_the_goal_off_centre_at_its_centre():
    # A goal 0.1 m ahead of the box (robot 1 strikes fast enough there) and a poke on the
    # face behind it that lands 0.044 m short of the centre, inside the 0.05 m region.
    s1 = load_scenario('s1')
    start = PlanarPose(0.45, 0.1, 0.0)
    problem = PlanningProblem(s1, start, GoalRegion((0.55, 0.1), 0.05))
    planner = make_planner('informed_pokerrt', s1, SimPropagator,
                           PlannerSettings(rollout_workers=1))
    try:
        field_, pokes_to_go = planner.goal_maps(problem.goal)
        search = _Search(problem, Termination(60.0, 1000), PokeTree(start, 0.1), field_,
                         pokes_to_go, np.random.default_rng(0), PlanningStats())

        def missed(speed: float) -> tuple[float, list[float]]:
            poke = face_poke(start, s1.object.size, 2, speed, planner.settings.d_extend,
                             s1.object.half_height, 0.01)
            outcome = next(planner.rollouts.outcomes([(start, poke)]))
            added = planner.aimed(search, 0, poke, outcome)
            return (math.dist(outcome.final_pose.position(), problem.goal.position),
                    [math.dist(search.tree.nodes[i].pose.position(), problem.goal.position)
                     for i in added])

        short, aimed = missed(0.45)
        assert CENTRED * 0.05 < short <= 0.05
        assert aimed and min(aimed) < short / 2, (short, aimed)
        centred, again = missed(0.6)
        assert centred <= CENTRED * 0.05 and again == []  # centred already: no more pokes
    finally:
        planner.close()


def test_a_reconnected_node_takes_its_subtree_along_with_fewer_pokes():
    # root -> a -> b -> c, and d hangs from the root: b is re-parented to d, one poke less.
    tree = PokeTree(PlanarPose(0.5, 0.0, 0.0), yaw_weight=0.2)
    poke = make_poke((0.455, 0.0), (-1.0, 0.0), 0.5, 0.03, 0.025)
    a = tree.add(PlanarPose(0.60, 0.00, 0.0), 0, poke)
    b = tree.add(PlanarPose(0.70, 0.00, 0.1), a, poke)
    c = tree.add(PlanarPose(0.80, 0.05, 0.2), b, poke)
    d = tree.add(PlanarPose(0.65, 0.02, 0.0), 0, poke)
    moved = PlanarPose(0.71, 0.01, 0.12)
    tree.reconnect(b, d, poke, moved)
    assert tree.nodes[b].parent == d and tree.nodes[b].pose == moved
    assert [tree.nodes[i].pokes for i in (b, c)] == [2, 3] == list(tree.poke_counts()[[b, c]])
    # c keeps its place relative to b, and its poke moves rigidly with b.
    expected = carry_pose(PlanarPose(0.80, 0.05, 0.2), PlanarPose(0.70, 0.00, 0.1), moved)
    assert distance(tree.nodes[c].pose, expected, 1.0) < 1e-12
    assert tree.nodes[c].action.contact_point != poke.contact_point
    assert tree.path_to(c) == [0, d, b, c]


def test_rewiring_prunes_a_pose_with_more_pokes_only_if_it_is_also_close_in_yaw():
    # Three poses 1 cm from a new node that needs fewer pokes: one turned by 90 degrees, one
    # by 180 (the same box), one by 2 degrees. A 2 cm radius with 0.1 m/rad of yaw.
    for yaw_weight, pruned in ((0.1, [False, True, True]), (0.0, [True, True, True])):
        tree = PokeTree(PlanarPose(0.0, 0.0, 0.0), yaw_weight=0.2)
        chain = tree.add(PlanarPose(0.2, 0.0, 0.0), 0, None)
        turned = [tree.add(PlanarPose(0.31, 0.0, yaw), chain, None)
                  for yaw in (math.pi / 2, math.pi, math.radians(2))]
        new = tree.add(PlanarPose(0.3, 0.0, 0.0), 0, None)
        assert InformedPokeRRT.rewire(tree, new, radius=0.02, yaw_weight=yaw_weight)
        assert list(~tree.active[turned]) == pruned, yaw_weight
        assert tree.active[new]


@pytest.fixture(scope='module')
def s1_planner():
    planner = make_planner('pokerrt', load_scenario('s1'), SimPropagator)
    yield planner
    planner.close()


def test_time_budget_is_honoured_with_timeout(s1_planner):
    # A goal tolerance of 1 mm is practically unreachable: the planner must stop on time.
    problem = PlanningProblem.from_scenario(s1_planner.scenario, tolerance=0.001)
    result = s1_planner.solve(problem, Termination(time_budget_s=1.0, max_nodes=10_000), seed=3)
    assert result.status is PlanResult.TIMEOUT
    assert 'time budget' in result.reason
    assert result.stats.planning_time_s < 1.0 + 0.3


def test_node_limit_ends_with_no_plan(s1_planner):
    problem = PlanningProblem.from_scenario(s1_planner.scenario, tolerance=0.001)
    result = s1_planner.solve(problem, Termination(time_budget_s=60.0, max_nodes=3), seed=3)
    assert result.status is PlanResult.NO_PLAN
    assert result.stats.num_nodes == 3


def test_seeded_runs_repeat_exactly(s1_planner):
    problem = PlanningProblem.from_scenario(s1_planner.scenario)
    first = s1_planner.solve(problem, seed=11)
    second = s1_planner.solve(problem, seed=11)
    assert first.succeeded
    assert first.plan == second.plan
    assert first.stats.simulated_pokes == second.stats.simulated_pokes


@pytest.mark.parametrize('start, reason', [
    (PlanarPose(2.0, 0.0, 0.0), 'not fully on the table'),
    (PlanarPose(float('nan'), 0.0, 0.0), 'NaN'),
    (PlanarPose(1.25, 0.30, 0.0), "the object at (1.250, 0.300) is out of robot 1's reach"),
])
def test_invalid_starts_are_refused_with_a_reason(s1_planner, start, reason):
    problem = PlanningProblem(s1_planner.scenario, start, s1_planner.scenario.goal)
    result = s1_planner.solve(problem)
    assert result.status is PlanResult.INVALID_START
    assert reason in result.reason


@pytest.mark.parametrize('scenario_name, goal_position, reason', [
    ('s2', lambda scenario: scenario.obstacles[0].center, 'cannot rest at the goal'),
    ('s6', lambda scenario: (1.50, 0.0), 'farther than any poke'),
])
def test_invalid_goals_are_refused_with_a_reason(scenario_name, goal_position, reason):
    scenario = load_scenario(scenario_name)
    planner = make_planner('pokerrt', scenario, SimPropagator)
    try:
        goal = type(scenario.goal)(goal_position(scenario), 0.05)
        result = planner.solve(PlanningProblem(scenario, scenario.object.start, goal))
    finally:
        planner.close()
    assert result.status is PlanResult.INVALID_GOAL
    assert reason in result.reason


def test_informed_pokerrt_never_returns_more_pokes_than_its_pokerrt_tree():
    scenario = load_scenario('s1')
    planner = make_planner('informed_pokerrt', scenario, SimPropagator,
                           PlannerSettings(refine_time_s=1.0))
    try:
        for seed in range(3):
            result = planner.solve(PlanningProblem.from_scenario(scenario), seed=seed)
            assert result.succeeded, result.reason
            assert result.stats.initial_pokes is not None
            assert result.plan.num_pokes <= result.stats.initial_pokes
    finally:
        planner.close()


def test_informed_pokerrt_stops_refining_once_its_plan_has_the_predicted_pokes():
    scenario = load_scenario('s1')
    planner = make_planner('informed_pokerrt', scenario, SimPropagator,
                           PlannerSettings(refine_time_s=120.0))
    try:
        problem = PlanningProblem.from_scenario(scenario)
        _, pokes_to_go = planner.goal_maps(problem.goal)
        start = problem.start
        predicted = float(pokes_to_go.pokes_to_go(start.x, start.y, start.yaw))
        result = planner.solve(problem, seed=0)
    finally:
        planner.close()
    assert result.succeeded, result.reason
    assert result.plan.num_pokes <= predicted
    assert result.stats.planning_time_s < 60.0  # it did not refine for its whole 120 s


def _informed_s1(**settings) -> PlanningResult:
    """Informed PokeRRT's answer in S1 (seed 0, 60 s) with `settings`."""
    scenario = load_scenario('s1')
    planner = make_planner('informed_pokerrt', scenario, SimPropagator,
                           PlannerSettings(time_budget_s=60.0, **settings))
    try:
        return planner.solve(PlanningProblem.from_scenario(scenario), seed=0)
    finally:
        planner.close()


def _informed_s1_failure(**settings) -> PlanningResult:
    """`_informed_s1`, expected to end with NO_PLAN inside its budget."""
    result = _informed_s1(**settings)
    assert result.status is PlanResult.NO_PLAN, result.reason
    assert result.stats.planning_time_s < 60.0
    return result


def test_informed_pokerrt_starts_over_once_when_its_node_limit_fills_without_a_plan():
    # S1 takes about 40 nodes: 8 fill up before a plan. With a retry weight equal to the
    # rewiring weight there is no second search; with another, one more.
    iterations = {}
    for retry in (0.0, 0.1):
        result = _informed_s1_failure(max_nodes=8, retry_rewire_yaw_weight=retry)
        assert 'node limit' in result.reason
        iterations[retry] = result.stats.iterations
    assert iterations[0.1] > iterations[0.0]


def test_informed_pokerrt_starts_a_search_whose_tree_died_over_with_a_new_tree():
    # A rewiring radius of a metre makes the start dominate every node a poke adds, so the
    # start is the only node left to extend and retires after two failed extensions: the
    # tree dies well inside the budget. Each restart searches again from the start.
    iterations = {}
    for restarts in (0, 2):
        result = _informed_s1_failure(rewire_radius_fraction=10.0, max_extension_failures=2,
                                      dead_tree_restarts=restarts)
        assert 'failed to extend' in result.reason
        assert result.stats.restarts == restarts
        iterations[restarts] = result.stats.iterations
    # each restart extends its start at least max_extension_failures times before it retires
    assert iterations[2] >= iterations[0] + 2 * 2


def test_informed_pokerrt_starts_a_search_over_when_it_runs_past_restart_after_s():
    # S1's plan takes far more than a millisecond of search: the first trees run out of
    # patience, and since each new one is allowed twice as long, one still finds a plan.
    found = {}
    for patience in (0.0, 0.001):
        found[patience] = _informed_s1(restart_after_s=patience)
        assert found[patience].status is PlanResult.SUCCESS, found[patience].reason
    assert found[0.0].stats.restarts == 0
    assert found[0.001].stats.restarts >= 1


def test_a_start_touching_an_obstacle_is_accepted_but_not_one_inside_it():
    scenario = load_scenario('s2')
    planner = make_planner('pokerrt', scenario, SimPropagator)
    try:
        box = scenario.obstacles[0]
        half = scenario.object.size[0] / 2.0
        touching = PlanarPose(box.center[0] - box.size[0] / 2.0 - half + 0.002, box.center[1], 0.0)
        inside = PlanarPose(box.center[0] - box.size[0] / 2.0 - half + 0.03, box.center[1], 0.0)
        assert planner.check_problem(PlanningProblem(scenario, touching, scenario.goal)) is None
        status, reason = planner.check_problem(PlanningProblem(scenario, inside, scenario.goal))
        assert status is PlanResult.INVALID_START and 'overlaps obstacle' in reason
    finally:
        planner.close()


@pytest.mark.parametrize('name', ['pokerrt', 'informed_pokerrt'])
def test_a_box_left_under_s5s_lintel_is_unmovable_at_once(name):
    # Straddling S5's tunnel (a disturbed run left it there): the divider blocks the arm on
    # both sides. Known before any search (`TunnelTraps`), not after hundreds of pokes.
    scenario = load_scenario('s5')
    planner = make_planner(name, scenario, SimPropagator, PlannerSettings(time_budget_s=60.0))
    try:
        stuck = PlanarPose(0.499, -0.007, -0.42)
        result = planner.solve(PlanningProblem(scenario, stuck, scenario.goal), seed=0)
    finally:
        planner.close()
    assert result.status is PlanResult.NO_PLAN and result.unmovable
    assert "moves the object at (0.499, -0.007): it rests under a tunnel's lintel" \
        in result.reason
    assert result.stats.simulated_pokes == 0


def test_a_box_where_every_strike_is_infeasible_is_unmovable():
    # Beyond S6's poking reach (a disturbed run left it there), though a contour point is
    # still within arm_reach: the search finds every candidate infeasible.
    scenario = load_scenario('s6')
    planner = make_planner('informed_pokerrt', scenario, SimPropagator,
                           PlannerSettings(time_budget_s=60.0))
    try:
        stranded = PlanarPose(0.884, 0.021, 0.0)
        result = planner.solve(PlanningProblem(scenario, stranded, scenario.goal), seed=0)
    finally:
        planner.close()
    assert result.status is PlanResult.NO_PLAN and result.unmovable
    assert 'no poke of robot 1 moves the object at (0.884, 0.021): every one tried from ' \
        'there was infeasible' in result.reason
