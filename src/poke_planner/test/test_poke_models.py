"""Unit tests of informed PokeRRT's models: goal distance field, strike speed map, random-poke data set,
aimed pokes and pokes-to-go map. Each checks a model against what it stands for (geometry, the simulator)."""
import math

import numpy as np
import pytest

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import face_at, face_poke, make_poke, perimeter, struck_face
from poke_interfaces_py.outcome import Infeasibility
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning.models.goal_distance import GoalDistanceField
from poke_planner.planning.models.poke_aim import PokeAim
from poke_planner.planning.models.poke_dataset import (
    PokeDataset, load_or_compute_speed_map, load_or_generate,
)
from poke_planner.planning.models.pokes_to_go import MapStopped, PokesToGoMap
from poke_planner.planning.models.strike_grid import RESOLUTION as STRIKE_CELL, StrikeGrid
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

SETTINGS = PlannerSettings()


@pytest.fixture(scope='module')
def s1():
    return load_scenario('s1')


@pytest.fixture(scope='module')
def models(s1):
    rollouts = Rollouts(SimPropagator, s1)
    yield (load_or_generate(s1, SETTINGS, rollouts),
           load_or_compute_speed_map(s1, SETTINGS, SimPropagator))
    rollouts.close()


def gap(scenario, x, y):
    gx, gy = scenario.goal.position
    return math.hypot(x - gx, y - gy) - scenario.goal.tolerance


def test_distance_field_is_the_straight_gap_on_an_empty_table_and_zero_in_the_goal(s1):
    field = GoalDistanceField(s1, s1.goal)
    start = s1.object.start
    assert field.distance(*s1.goal.position) == 0.0
    assert gap(s1, start.x, start.y) <= field.distance(start.x, start.y) <= \
        1.03 * gap(s1, start.x, start.y) + 0.02


def test_distance_field_goes_round_obstacles_and_is_infinite_inside_them():
    s3 = load_scenario('s3')
    field = GoalDistanceField(s3, s3.goal)
    obstacle = s3.obstacles[0].center
    assert math.isinf(field.distance(*obstacle))
    # Just before the obstacle on the start-goal line the way round is longer than the gap.
    x, y = obstacle[0] - 0.12, obstacle[1]
    assert field.distance(x, y) > gap(s3, x, y) + 0.02
    assert not field.clear(obstacle[0] - 0.06, obstacle[1], field.slide_radius)
    assert not field.slide_is_clear(np.array(x), np.array(y), np.array(0.24), np.array(0.0))


def test_strike_speed_map_predicts_the_simulators_speed_limit(s1, models):
    _, speed_map = models
    propagator = SimPropagator(s1)
    try:
        rng = np.random.default_rng(3)
        errors = []
        for _ in range(40):
            r, bearing, yaw = rng.uniform(0.35, 0.75), rng.uniform(-0.8, 0.8), rng.uniform(-3, 3)
            striking = (r * math.cos(bearing), r * math.sin(bearing))
            direction = (math.cos(yaw), math.sin(yaw))
            contact = (striking[0] + 0.03 * direction[0], striking[1] + 0.03 * direction[1])
            action = make_poke(contact, (-direction[0], -direction[1]), 1.0, 0.03,
                               s1.object.half_height)
            limit = propagator.max_speed(PlanarPose(-0.6, 0.0, 0.0), action)
            true = 0.0 if isinstance(limit, Infeasibility) else min(limit, 1.0)
            predicted = min(float(speed_map.max_speed(*striking, yaw)), 1.0)
            errors.append(abs(predicted - true))
    finally:
        propagator.close()
    # Off by under 0.05 m/s for most strikes; the misses are at the edge of the reach, where
    # interpolation mixes feasible and infeasible grid points.
    assert np.median(errors) < 0.02
    assert np.mean(np.array(errors) < 0.05) >= 0.8


def test_strike_speed_map_has_radial_strikes_slower_than_across_and_none_beyond_reach(models):
    _, speed_map = models
    radial, across = speed_map.max_speed(0.55, 0.0, 0.0), speed_map.max_speed(0.55, 0.0, math.pi / 2)
    assert 0.4 < radial < across
    assert speed_map.max_speed(1.2, 0.0, math.pi / 2) == 0.0


def test_data_set_predictions_transfer_to_other_resting_poses(s1, models):
    """A poke's displacement in the object's frame is what the simulator does elsewhere too."""
    dataset, _ = models
    assert len(dataset.rows) > 0.7 * SETTINGS.dataset_size
    propagator = SimPropagator(s1)
    try:
        errors = []
        for row in range(0, 60, 4):
            if dataset.rows[row, 1] > 0.6:
                continue  # fast pokes are infeasible at some of these poses
            for pose in (PlanarPose(0.45, -0.1, 0.3), PlanarPose(0.55, 0.15, -2.0)):
                action = dataset.action(row, pose, SETTINGS.d_extend, s1.object.half_height)
                outcome = propagator.propagate(pose, action)
                if outcome.ok:
                    predicted = dataset.predict(pose)[row]
                    errors.append(math.hypot(outcome.final_pose.x - predicted[0],
                                             outcome.final_pose.y - predicted[1]))
    finally:
        propagator.close()
    assert len(errors) >= 8
    assert np.median(errors) < 0.01


def synthetic_slide(size, face, offset, speed):
    """A model object's slide in its frame: 0.4 v^2 m long, turned 4 rad/m of offset away
    from the face's inward normal."""
    normal = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[face]
    inward, tangent = (-normal[0], -normal[1]), (-normal[1], normal[0])
    length, turn = 0.4 * speed ** 2, 4.0 * offset
    along, across = length * math.cos(turn), length * math.sin(turn)
    return (along * inward[0] + across * tangent[0], along * inward[1] + across * tangent[1])


def test_an_aimed_poke_is_the_one_the_data_sets_local_model_says_ends_on_target():
    """On an object whose slides the data set describes exactly, one aim is exact: the offset
    that turns the slide onto the target, the speed that makes it as long."""
    size = (0.09, 0.12, 0.06)
    rng = np.random.default_rng(0)
    rows = []
    for s, speed in zip(rng.uniform(0.0, perimeter(size), 400), rng.uniform(0.3, 1.0, 400)):
        face, offset = face_at(size, s)
        rows.append((s, speed, *synthetic_slide(size, face, offset, speed), 0.0, 0.0))
    aim = PokeAim(PokeDataset(np.array(rows), size), SETTINGS.d_extend, SETTINGS.corner_margin)
    start = PlanarPose(0.5, 0.1, 0.7)
    c, s = math.cos(start.yaw), math.sin(start.yaw)

    def world_end(face, offset, speed):
        dx, dy = synthetic_slide(size, face, offset, speed)
        return PlanarPose(start.x + c * dx - s * dy, start.y + s * dx + c * dy, start.yaw)

    poke = face_poke(start, size, 2, 0.6, SETTINGS.d_extend, 0.03, 0.01)
    wanted = world_end(2, -0.005, 0.7)
    aimed = aim.aim(start, poke, world_end(2, 0.01, 0.6), (wanted.x, wanted.y))
    face, offset = struck_face(start, size, aimed)
    assert face == 2
    assert offset == pytest.approx(-0.005, abs=1e-3)
    assert aimed.speed == pytest.approx(0.7, rel=0.01)
    assert aimed.height == poke.height
    behind = world_end(0, 0.0, 0.5)  # the opposite face's slide: away from face 2
    assert aim.aim(start, poke, world_end(2, 0.01, 0.6), (behind.x, behind.y)) is None


def test_an_aimed_poke_stops_closer_to_its_target_in_the_simulator(s1, models):
    """A poke stopped short of its target, or past it, and a little to one side: the aimed
    poke stops several times closer (what aiming buys the goal expansion). A face turns its
    slides by a few degrees at most, so the targets lie within a tenth of the slide aside."""
    dataset, _ = models
    aim = PokeAim(dataset, SETTINGS.d_extend, SETTINGS.corner_margin)
    propagator = SimPropagator(s1)
    try:
        misses = []
        start = PlanarPose(0.45, -0.05, 0.2)
        for face, offset, speed, (longer, aside) in (
                (2, 0.0, 0.5, (0.4, 0.0)), (2, 0.02, 0.6, (-0.3, 0.05)),
                (1, -0.01, 0.55, (0.2, -0.08)), (3, 0.015, 0.45, (0.5, 0.1))):
            poke = face_poke(start, s1.object.size, face, speed, SETTINGS.d_extend,
                             s1.object.half_height, offset)
            end = propagator.propagate(start, poke).final_pose
            dx, dy = end.x - start.x, end.y - start.y
            target = (end.x + longer * dx - aside * dy, end.y + longer * dy + aside * dx)
            aimed = aim.aim(start, poke, end, target)
            stop = propagator.propagate(start, aimed).final_pose
            misses.append(math.hypot(stop.x - target[0], stop.y - target[1]) /
                          math.hypot(target[0] - end.x, target[1] - end.y))
    finally:
        propagator.close()
    assert np.median(misses) < 0.35, misses


def test_pokes_to_go_is_zero_in_the_goal_and_needs_more_pokes_farther_away(s1, models):
    dataset, speed_map = models
    field = GoalDistanceField(s1, s1.goal)
    strikes = StrikeGrid(s1.table, s1.static_boxes(), speed_map, SETTINGS.d_extend)
    pokes = PokesToGoMap(s1.table, s1.goal, field, dataset, strikes, s1.poking_robot.base,
                         SETTINGS.d_extend, SETTINGS.speed_margin)
    assert pokes.pokes_to_go(*s1.goal.position, 0.0) == 0.0
    start = s1.object.start
    from_start = pokes.pokes_to_go(start.x, start.y, start.yaw)
    # At least the distance left over the longest poke, and within the planners' reach.
    assert math.ceil(gap(s1, start.x, start.y) / dataset.max_displacement) <= from_start <= 6
    assert pokes.pokes_to_go(0.3, -0.05, 0.0) >= from_start
    assert math.isinf(pokes.pokes_to_go(5.0, 0.0, 0.0))


def test_building_the_pokes_to_go_map_stops_when_asked(s1, models):
    """A cancelled request does not wait for its goal's map (1-2 s): the build asks `stop`
    as it goes and gives up at once."""
    dataset, speed_map = models
    field = GoalDistanceField(s1, s1.goal)
    strikes = StrikeGrid(s1.table, s1.static_boxes(), speed_map, SETTINGS.d_extend)
    asked = []

    def stop_on_the_third_question() -> bool:
        asked.append(True)
        return len(asked) >= 3
    with pytest.raises(MapStopped):
        PokesToGoMap(s1.table, s1.goal, field, dataset, strikes, s1.poking_robot.base,
                     SETTINGS.d_extend, SETTINGS.speed_margin, stop_on_the_third_question)
    assert len(asked) == 3


def test_strike_grid_reads_the_speed_map_and_a_wider_margin_only_removes_pokes(s1, models):
    dataset, speed_map = models
    strikes = StrikeGrid(s1.table, s1.static_boxes(), speed_map, SETTINGS.d_extend)
    rng = np.random.default_rng(4)
    x, y, yaw = rng.uniform(0.3, 0.8, 200), rng.uniform(-0.4, 0.4, 200), rng.uniform(-3, 3, 200)
    i = np.floor((x - s1.table.x_min) / STRIKE_CELL).astype(int)
    j = np.floor((y - s1.table.y_min) / STRIKE_CELL).astype(int)
    gap_ = np.abs(strikes.max_speed(i, j, strikes.direction_bin(yaw))
                  - speed_map.max_speed(x, y, yaw))
    assert np.median(gap_) < 0.02  # the same limits, up to the grid's 5 mm and 5 degrees
    field = GoalDistanceField(s1, s1.goal)
    start = s1.object.start
    cells = np.linspace(0.3, 0.7, 9)
    counts = []
    for margin in (0.0, 0.3):
        pokes = PokesToGoMap(s1.table, s1.goal, field, dataset, strikes, s1.poking_robot.base,
                             SETTINGS.d_extend, margin)
        counts.append(np.array([pokes.pokes_to_go(cx, cy, start.yaw)
                                for cx in cells for cy in cells - 0.2]))
    # Keeping strikes further below the arm's limit leaves fewer pokes: never fewer to go.
    assert (counts[1] >= counts[0]).all() and (counts[1] > counts[0]).any()
