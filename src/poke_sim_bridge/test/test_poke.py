"""Behaviour of the simulated poke: the properties that a broken simulator would violate."""
import math

import pytest

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.outcome import InfeasibleKind
from poke_interfaces_py.scenario import Box, Table
from poke_interfaces_py.geometry import face_poke
from poke_sim_bridge.poke import PokeSimulator, StrikeConfigurations
from poke_sim_bridge.world import PokeWorld

from sim_test_worlds import BOX_SIZE, START, make_scenario

pytestmark = pytest.mark.unit

D_EXTEND = 0.03
HEIGHT = BOX_SIZE[2] / 2.0
MINUS_X_FACE, MINUS_Y_FACE = 2, 3  # striking these faces pushes along +x and +y


def poke(face: int, speed: float, offset: float = 0.0, pose: PlanarPose = START,
         d_extend: float = D_EXTEND):
    return face_poke(pose, BOX_SIZE, face, speed, d_extend, HEIGHT, offset)


def test_centred_poke_moves_object_along_strike_direction(simulator):
    outcome = simulator.simulate(START, poke(MINUS_X_FACE, 0.5))
    assert outcome.ok, outcome.reason
    end = outcome.final_pose
    assert end.x - START.x > 0.02
    assert abs(end.y - START.y) < 0.1 * (end.x - START.x)
    assert abs(end.yaw) < math.radians(3.0)


def test_faster_poke_moves_object_farther(simulator):
    distances = []
    for speed in (0.3, 0.5, 0.7):
        outcome = simulator.simulate(START, poke(MINUS_Y_FACE, speed))
        assert outcome.ok, outcome.reason
        distances.append(outcome.final_pose.distance_to(START))
    assert distances[0] < distances[1] < distances[2]


def test_off_centre_poke_turns_object(simulator):
    centred = simulator.simulate(START, poke(MINUS_X_FACE, 0.6)).final_pose
    off_centre = simulator.simulate(START, poke(MINUS_X_FACE, 0.6, offset=0.04)).final_pose
    assert abs(off_centre.yaw) > math.radians(5.0)
    assert abs(off_centre.yaw) > 5 * abs(centred.yaw)


def test_same_poke_from_same_state_gives_same_result(simulator):
    action = poke(MINUS_X_FACE, 0.6, offset=0.03)
    first = simulator.simulate(START, action)
    simulator.simulate(PlanarPose(0.45, 0.1, 0.4), poke(MINUS_Y_FACE, 0.5))  # other history
    second = simulator.simulate(START, action)
    with PokeWorld(make_scenario()) as fresh_world:
        fresh = PokeSimulator(fresh_world).simulate(START, action)
    assert first.final_pose == second.final_pose == fresh.final_pose
    assert first.sim_time == second.sim_time == fresh.sim_time


def test_snapshot_restore_puts_object_back(simulator):
    world = simulator.world
    world.place_object(START)
    snapshot = world.snapshot()
    simulator.simulate(START, poke(MINUS_X_FACE, 0.5))
    assert world.object_pose().distance_to(START) > 0.02
    world.restore(snapshot)
    assert world.object_pose().distance_to(START) < 1e-9


def test_hard_poke_towards_table_edge_reports_object_off_table():
    edge_table = Table(0.15, 1.35, -0.5, 0.13)
    near_edge = PlanarPose(0.50, 0.02, 0.0)
    with PokeWorld(make_scenario(table=edge_table)) as world:
        outcome = PokeSimulator(world).simulate(near_edge, poke(MINUS_Y_FACE, 0.9, pose=near_edge))
    assert outcome.off_table
    assert not outcome.ok
    assert 'left the table' in outcome.reason


def test_strike_through_obstacle_reports_collision():
    # A thin wall standing right in front of the object's far face: the object hits it.
    wall = Box(center=(0.58, 0.0), size=(0.02, 0.3, 0.1))
    with PokeWorld(make_scenario(obstacles=(wall,))) as world:
        outcome = PokeSimulator(world).simulate(START, poke(MINUS_X_FACE, 0.6))
    assert outcome.object_collision
    assert 'obstacle' in outcome.reason


def test_an_object_resting_against_a_wall_slides_along_it_but_still_hits_another():
    # A wall along the object's +y face, touching it, from just past the striking hand on;
    # striking the -x face slides the object along the wall.
    side = Box(center=(0.63, BOX_SIZE[1] / 2.0 + 0.01), size=(0.28, 0.02, 0.1))
    front = Box(center=(0.6, 0.0), size=(0.02, 0.1, 0.1))  # across the slide's way
    with PokeWorld(make_scenario(obstacles=(side,))) as world:
        slide = PokeSimulator(world).simulate(START, poke(MINUS_X_FACE, 0.5))
    with PokeWorld(make_scenario(obstacles=(side, front))) as world:
        blocked = PokeSimulator(world).simulate(START, poke(MINUS_X_FACE, 0.5))
    assert slide.ok, slide.reason
    assert slide.final_pose.x - START.x > 0.03
    assert blocked.object_collision


def test_arm_sweeping_into_obstacle_reports_arm_collision():
    # A post beside the strike path, low enough that the hand sweeps through it.
    post = Box(center=(0.435, 0.06), size=(0.02, 0.02, 0.1))
    with PokeWorld(make_scenario(obstacles=(post,))) as world:
        outcome = PokeSimulator(world).simulate(START, poke(MINUS_X_FACE, 0.5))
    assert not outcome.ok
    assert outcome.arm_collision or 'collides' in outcome.reason


def test_execution_refuses_a_strike_whose_path_touches_an_obstacle_between_its_ends():
    # A thin post just ahead of the hand at the contact point: the striking and contact
    # configurations are both clear, the follow-through is not. The driver refuses before
    # it moves instead of sweeping the arm into the post.
    post = Box(center=(0.483, 0.07), size=(0.003, 0.01, 0.1))
    with PokeWorld(make_scenario(obstacles=(post,)), robots='all') as world:
        simulator = PokeSimulator(world)
        action = poke(MINUS_X_FACE, 0.5)
        assert isinstance(simulator.strike_configurations(action), StrikeConfigurations)
        world.place_object(START)
        executed = simulator.execute(action)
        assert executed.infeasibility is not None
        assert executed.infeasibility.kind is InfeasibleKind.STRIKE_PATH_COLLISION
        assert world.object_pose().distance_to(START) < 1e-3


def test_a_poke_the_arm_cannot_come_down_to_is_infeasible_in_rollouts_too(simulator):
    # Close to the base, striking back towards it: the striking point is reachable, the
    # point 12 cm above it (where the driver's arm comes down from) is not.
    pose = PlanarPose(0.44, 0.16, 2.7)
    action = poke(MINUS_Y_FACE, 0.5, pose=pose)
    rollout = simulator.simulate(pose, action)
    assert rollout.infeasibility is not None
    assert rollout.infeasibility.kind is InfeasibleKind.NO_APPROACH
    assert simulator.max_speed(pose, action) == rollout.infeasibility
    with PokeWorld(make_scenario()) as world:
        world.place_object(pose)
        executed = PokeSimulator(world).execute(action)
    assert executed.infeasibility == rollout.infeasibility


def test_poke_beyond_joint_velocity_limits_is_refused_with_reason(simulator):
    outcome = simulator.simulate(START, poke(MINUS_X_FACE, 1.0))
    assert outcome.infeasibility is not None
    assert 'joint velocity limits' in outcome.reason
    assert outcome.final_pose is None
    # It says how fast the same strike could be made, and it can be made that fast.
    fastest = outcome.infeasibility.max_speed
    assert fastest == pytest.approx(simulator.max_speed(START, poke(MINUS_X_FACE, 1.0)))
    assert 0.3 < fastest < 1.0
    assert simulator.simulate(START, poke(MINUS_X_FACE, 0.99 * fastest)).ok


def test_unreachable_striking_point_is_refused(simulator):
    far = PlanarPose(1.2, 0.0, 0.0)
    outcome = simulator.simulate(far, poke(MINUS_X_FACE, 0.5, pose=far))
    assert 'out of reach' in outcome.reason


def test_executed_poke_moves_the_object_like_the_rollout_without_teleporting_it():
    with PokeWorld(make_scenario(), robots='all') as world:
        simulator = PokeSimulator(world)
        action = poke(MINUS_X_FACE, 0.5)
        predicted = simulator.simulate(START, action).final_pose
        world.place_object(START)
        phases, step_times = [], []
        executed = simulator.execute(action, step_times.append, phases.append)
    assert executed.ok, executed.reason
    assert phases == ['MOVING', 'STRIKING', 'RETRACTING']
    assert executed.final_pose.distance_to(predicted) < 0.02
    assert executed.sim_time > 1.0  # approach, strike, retract and slide all took sim time
    # on_step hears every step's time since the poke began, the strike's steps included
    # (the sim bridge's /clock follows it).
    assert step_times[-1] == executed.sim_time
    assert all(later - earlier == pytest.approx(world.time_step)
               for earlier, later in zip(step_times, step_times[1:]))


def test_poke_outcome_does_not_depend_on_history_near_obstacles():
    import numpy as np
    from poke_interfaces_py.geometry import contour_point, make_poke, perimeter
    posts = (Box((0.62, 0.12), (0.08, 0.08, 0.1)), Box((0.62, -0.2), (0.08, 0.08, 0.1)))
    scenario = make_scenario(obstacles=posts)
    rng = np.random.default_rng(0)
    cases = []
    for _ in range(40):
        pose = PlanarPose(float(rng.uniform(0.35, 0.55)), float(rng.uniform(-0.25, 0.25)),
                          float(rng.uniform(-3.0, 3.0)))
        point, normal, _ = contour_point(pose, BOX_SIZE, float(rng.uniform(0, perimeter(BOX_SIZE))))
        cases.append((pose, make_poke(point, normal, float(rng.uniform(0.3, 0.7)), D_EXTEND, HEIGHT)))
    with PokeWorld(scenario) as world:
        simulator = PokeSimulator(world)
        with_history = [simulator.simulate(pose, action).final_pose for pose, action in cases]
    for (pose, action), expected in zip(cases[::4], with_history[::4]):
        with PokeWorld(scenario) as fresh:
            assert PokeSimulator(fresh).simulate(pose, action).final_pose == expected


def test_a_world_rebuilt_to_free_memory_simulates_as_before(monkeypatch):
    import poke_sim_bridge.world as world_module
    monkeypatch.setattr(world_module, 'REBUILD_AFTER_PLACEMENTS', 2)
    action = poke(MINUS_X_FACE, 0.6, offset=0.03)
    with PokeWorld(make_scenario()) as world:
        simulator = PokeSimulator(world)
        ids = (world.table, world.obstacles, world.arm.body)
        outcomes = [simulator.simulate(START, action) for _ in range(5)]  # two rebuilds
        held = world.arm.configuration() + 0.1
        world.arm.set_configuration(held)
        world.place_object(PlanarPose(0.45, 0.1, 0.4))  # the third rebuild
        assert (world.table, world.obstacles, world.arm.body) == ids
        assert world.arm.configuration() == pytest.approx(held)
    assert world.object is not None
    assert len({(o.final_pose, o.sim_time) for o in outcomes}) == 1


def test_reanchored_poke_moves_rigidly_with_the_object():
    import pytest
    from poke_interfaces_py.geometry import reanchor
    planned = PlanarPose(0.5, 0.0, 0.0)
    observed = PlanarPose(0.52, 0.01, math.pi / 2)
    moved = reanchor(poke(MINUS_X_FACE, 0.5, offset=0.02), planned, observed)
    expected = face_poke(observed, BOX_SIZE, MINUS_X_FACE, 0.5, D_EXTEND, HEIGHT, 0.02)
    for got, want in ((moved.contact_point, expected.contact_point),
                      (moved.normal, expected.normal),
                      (moved.striking_point, expected.striking_point)):
        assert got == pytest.approx(want, abs=1e-12)
    assert moved.speed == 0.5


def test_a_carried_pose_keeps_its_place_and_turn_relative_to_the_object():
    import pytest
    from poke_interfaces_py.geometry import carry_pose
    planned, observed = PlanarPose(0.5, 0.0, 0.0), PlanarPose(0.52, 0.01, math.pi / 2)
    landing = PlanarPose(0.6, 0.0, 0.3)  # 0.1 m ahead of the object, turned by 0.3 rad
    carried = carry_pose(landing, planned, observed)
    assert (carried.x, carried.y, carried.yaw) == pytest.approx((0.52, 0.11, math.pi / 2 + 0.3),
                                                                abs=1e-12)
    itself = carry_pose(planned, planned, observed)
    assert (itself.x, itself.y, itself.yaw) == pytest.approx((observed.x, observed.y, observed.yaw),
                                                             abs=1e-12)


def test_a_refused_striking_configuration_says_what_the_arm_touches(simulator):
    # The hand waiting to strike the -x face: inside a post standing there, or pressed
    # against the object itself (no run-up at all).
    striking_x = START.x - BOX_SIZE[0] / 2.0 - D_EXTEND
    post = Box(center=(striking_x, START.y), size=(0.02, 0.02, 0.1))
    with PokeWorld(make_scenario(obstacles=(post,))) as world:
        blocked = PokeSimulator(world).simulate(START, poke(MINUS_X_FACE, 0.5))
    pressed = simulator.simulate(START, poke(MINUS_X_FACE, 0.5, d_extend=0.0))
    for outcome, what in ((blocked, 'an obstacle'), (pressed, 'the object')):
        assert outcome.infeasibility is not None
        assert outcome.infeasibility.kind is InfeasibleKind.STRIKING_POINT_COLLISION
        assert f'collides with {what} at the striking configuration' in outcome.reason
