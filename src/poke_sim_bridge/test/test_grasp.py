"""The simulated pick-and-place (poke_sim_bridge.grasp): it lifts the box, carries it and sets it
down where asked, in honest simulated time; it refuses an object too wide for the 10 cm
gripper and a place out of reach before anything moves; it reports a carry into an obstacle."""
import dataclasses
import math

import pytest

from poke_interfaces_py.domain import PickPlaceAction, PlanarPose
from poke_interfaces_py.outcome import InfeasibleKind
from poke_interfaces_py.scenario import Box
from poke_sim_bridge.grasp import GraspSettings, PickPlaceSimulator, width_across
from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.world import PokeWorld

from sim_test_worlds import BOX_SIZE, START, make_scenario

pytestmark = pytest.mark.unit

ACROSS_NARROW_SIDE = START.yaw + math.pi / 2.0  # the fingers close along the box's 9 cm side
PLACE = PlanarPose(0.62, 0.20, 0.5)
LIFT = 0.10


@pytest.fixture(scope='module')
def pick_place():
    with PokeWorld(make_scenario()) as world:
        yield PickPlaceSimulator(PokeSimulator(world))


def test_the_hand_opens_10_cm_and_holds_the_9_cm_box_only_across_its_narrow_side():
    settings = GraspSettings()
    assert settings.opening == 0.10 and settings.finger_limit > 0.05  # the URDF's: 0.04
    assert width_across(BOX_SIZE, 0.3, 0.3 + math.pi / 2.0) == pytest.approx(0.09)
    assert width_across(BOX_SIZE, 0.3, 0.3) == pytest.approx(0.14)
    assert width_across(BOX_SIZE, 0.3, 0.3 + math.pi / 4.0) > 0.16  # across the diagonal


def test_a_pick_and_place_lifts_the_box_and_sets_it_down_at_the_place(pick_place):
    world = pick_place.world
    steps = []
    outcome = pick_place.simulate(START, PickPlaceAction(START, ACROSS_NARROW_SIDE, PLACE, LIFT),
                                  on_step=lambda t: steps.append(
                                      (t, world.object_height(),
                                       max(world.arm.finger_positions()))))
    assert outcome.ok, outcome.reason
    half_height = BOX_SIZE[2] / 2.0
    lifted = [t for t, z, _ in steps if z - half_height > LIFT - 0.005]
    assert lifted, f'the box rose at most {max(z for _, z, _ in steps) - half_height:.3f} m'
    assert lifted[-1] - lifted[0] > 0.5  # carried so high for a while, not thrown up
    assert max(finger for *_, finger in steps) > 0.045  # open wider than the URDF allows
    assert outcome.final_pose.distance_to(PLACE) < 0.005
    assert outcome.final_pose.yaw_error_to(PLACE) < 0.03
    assert world.object_height() == pytest.approx(half_height, abs=1e-3)  # on the table again
    # The outcome's time is the simulated duration of every step, seconds of arm motion.
    assert outcome.sim_time == pytest.approx(steps[-1][0]) == pytest.approx(
        len(steps) * world.time_step)
    assert 3.0 < outcome.sim_time < 10.0


def test_the_same_pick_and_place_gives_the_same_outcome(pick_place):
    action = PickPlaceAction(START, ACROSS_NARROW_SIDE - math.pi, PLACE, LIFT)
    first = pick_place.simulate(START, action)
    with PokeWorld(make_scenario()) as world:
        fresh = PickPlaceSimulator(PokeSimulator(world)).simulate(START, action)
    assert first.ok and first.final_pose == fresh.final_pose
    assert first.sim_time == fresh.sim_time


def test_the_wide_box_of_s4_is_refused_before_anything_moves():
    scenario = make_scenario()
    wide = dataclasses.replace(scenario, object=dataclasses.replace(
        scenario.object, size=(0.11, 0.18, 0.11)))
    with PokeWorld(wide) as world:
        outcome = PickPlaceSimulator(PokeSimulator(world)).simulate(
            START, PickPlaceAction(START, ACROSS_NARROW_SIDE, PLACE, LIFT))
        assert world.object_pose().distance_to(START) < 1e-9
    assert outcome.infeasibility.kind is InfeasibleKind.GRASP_TOO_WIDE
    assert '11.0 cm' in outcome.reason and outcome.sim_time == 0.0 and not outcome.ok


def test_a_grasp_across_the_long_side_is_refused_as_too_wide(pick_place):
    outcome = pick_place.simulate(START, PickPlaceAction(START, START.yaw, PLACE, LIFT))
    assert outcome.infeasibility.kind is InfeasibleKind.GRASP_TOO_WIDE


def test_a_place_beyond_the_arms_reach_is_refused(pick_place):
    far = PlanarPose(0.92, 0.0, 0.0)  # in S6's goal region, 0.92 m from robot 1
    outcome = pick_place.simulate(START, PickPlaceAction(START, ACROSS_NARROW_SIDE, far, LIFT))
    assert outcome.infeasibility.kind is InfeasibleKind.PLACE_UNREACHABLE


def test_a_carry_into_a_wall_collides_and_one_lifted_above_it_does_not():
    # 15 cm tall, 3 cm thick, between the box (up to y = 0.07) and the place (from y = 0.16)
    wall = Box((0.56, 0.10), (0.40, 0.03, 0.15))
    place = PlanarPose(0.62, 0.24, 0.5)
    with PokeWorld(make_scenario(obstacles=(wall,))) as world:
        simulator = PickPlaceSimulator(PokeSimulator(world))
        low = simulator.simulate(START, PickPlaceAction(START, ACROSS_NARROW_SIDE, place, 0.05))
        high = simulator.simulate(START, PickPlaceAction(START, ACROSS_NARROW_SIDE, place, 0.18))
    assert low.arm_collision or low.object_collision
    assert not low.ok
    assert high.ok, high.reason
    assert high.final_pose.distance_to(place) < 0.005
