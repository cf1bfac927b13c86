"""Unit tests of the rollout workers and the hand clearance test: each is checked against the
simulator it stands in for."""
import math

import numpy as np
import pytest

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import contour_point, make_poke, perimeter
from poke_interfaces_py.outcome import InfeasibleKind, Infeasibility
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.models.hand_clearance import HandClearance
from poke_planner.planning.models.poke_dataset import load_or_compute_speed_map
from poke_planner.planning.models.strike_grid import RESOLUTION, StrikeGrid
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.validity import PoseValidity
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

COLLISIONS = {InfeasibleKind.STRIKING_POINT_COLLISION, InfeasibleKind.CONTACT_POINT_COLLISION}
UNREACHABLE = {InfeasibleKind.STRIKING_POINT_UNREACHABLE, InfeasibleKind.CONTACT_POINT_UNREACHABLE}


def random_pokes(scenario, count, seed, near_obstacles=False):
    """Valid resting poses with a contour poke each, within robot 1's reach."""
    rng = np.random.default_rng(seed)
    validity = PoseValidity(scenario, 0.005)
    boxes = scenario.static_boxes()
    size, height = scenario.object.size, scenario.object.half_height
    pokes = []
    while len(pokes) < count:
        if near_obstacles:
            box = boxes[rng.integers(len(boxes))]
            x, y = box.center[0] + rng.uniform(-0.3, 0.3), box.center[1] + rng.uniform(-0.25, 0.25)
        else:
            radius, bearing = rng.uniform(0.4, 0.65), rng.uniform(-0.8, 0.8)
            x, y = radius * math.cos(bearing), radius * math.sin(bearing)
        pose = PlanarPose(x, y, rng.uniform(-math.pi, math.pi))
        if not 0.3 < math.hypot(x, y) < 0.8 or not validity.is_valid(pose):
            continue
        point, normal, corner = contour_point(pose, size, rng.uniform(0.0, perimeter(size)))
        if corner >= 0.01:
            pokes.append((pose, make_poke(point, normal, rng.uniform(0.3, 1.0), 0.03, height)))
    return pokes


def test_two_workers_answer_like_the_planning_process_in_the_same_order():
    s3 = load_scenario('s3')
    pokes = random_pokes(s3, 8, seed=3)
    local, pool = Rollouts(SimPropagator, s3), Rollouts(SimPropagator, s3, workers=2)
    try:
        assert pool.max_speeds(pokes) == local.max_speeds(pokes)
        expected = [outcome.final_pose for outcome in local.outcomes(pokes)]
        assert [outcome.final_pose for outcome in pool.outcomes(pokes)] == expected
        assert pool.max_speeds([]) == [] and list(pool.outcomes([])) == []
    finally:
        local.close()
        pool.close()


def test_a_planner_on_two_rollout_workers_finds_the_same_plan():
    s1 = load_scenario('s1')
    plans = []
    for workers in (1, 2):
        planner = make_planner('pokerrt', s1, SimPropagator, PlannerSettings(rollout_workers=workers))
        try:
            plans.append(planner.solve(PlanningProblem.from_scenario(s1), seed=2).plan)
        finally:
            planner.close()
    assert plans[0] is not None and plans[0] == plans[1]


def grid_speed(grid, scenario, action):
    """The strike grid's limit for `action`'s strike."""
    i = np.floor((action.striking_point[0] - scenario.table.x_min) / RESOLUTION).astype(int)
    j = np.floor((action.striking_point[1] - scenario.table.y_min) / RESOLUTION).astype(int)
    return float(grid.max_speed(np.array(i), np.array(j),
                                grid.direction_bin(action.direction_yaw)))


def test_hand_clearance_never_refuses_a_strike_the_simulator_allows():
    s5 = load_scenario('s5')
    hand = HandClearance(s5.static_boxes(), 0.03)
    speed_map = load_or_compute_speed_map(s5, PlannerSettings(), SimPropagator)
    grid = StrikeGrid(s5.table, s5.static_boxes(), speed_map, 0.03)
    blocked = free = 0
    with SimPropagator(s5) as simulator:
        for pose, action in random_pokes(s5, 150, seed=5, near_obstacles=True):
            limit = simulator.max_speed(pose, action)
            if isinstance(limit, Infeasibility) and limit.kind in UNREACHABLE:
                continue  # refused whatever the hand would touch
            collides = isinstance(limit, Infeasibility) and limit.kind in COLLISIONS
            predicted = bool(hand.blocked(*action.striking_point, action.direction_yaw))
            assert not predicted or collides, (pose, action, limit)
            # The grid's hand test is a coarser, more permissive reading of the same test: where
            # the exact test and the speed map let a strike through, so does the grid.
            exact_limit = float(speed_map.max_speed(*action.striking_point,
                                                    action.direction_yaw))
            if not predicted and exact_limit > 0.3:
                assert grid_speed(grid, s5, action) > 0.0, (pose, action)
            blocked += predicted
            free += not collides
    assert blocked >= 10 and free >= 10  # the sample had both kinds of strike


def test_hand_clearance_blocks_a_strike_along_a_wall_and_nothing_on_an_empty_table():
    s5 = load_scenario('s5')  # a divider along x at y = 0, 4 cm thick
    hand = HandClearance(s5.static_boxes(), 0.03)
    x = 0.3  # beside the wall, away from the tunnel
    # Striking along the wall 3 cm from its face: the 20 cm wide hand reaches over it.
    assert hand.blocked(x, 0.05, 0.0)
    # The same strike 12 cm from the face, and striking away from the wall, are free.
    assert not hand.blocked(x, 0.14, 0.0)
    assert not hand.blocked(x, 0.08, math.pi / 2)
    assert not HandClearance((), 0.03).blocked(x, 0.05, 0.0)
