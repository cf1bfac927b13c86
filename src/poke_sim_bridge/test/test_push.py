"""Behaviour of the simulated push: the hand keeps contact and the object goes where the hand
takes it; pushes the arm cannot make are refused with their kind; execution moves the object
as the rollout predicts, in honest simulated time."""
import math

import numpy as np
import pybullet as pb
import pytest

from poke_interfaces_py.domain import PlanarPose, PushAction
from poke_interfaces_py.geometry import face_poke, make_push, reanchor
from poke_interfaces_py.outcome import InfeasibleKind
from poke_interfaces_py.scenario import Box
from poke_sim_bridge.panda import EE_LINK
from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.push import PushSimulator
from poke_sim_bridge.world import PokeWorld

from sim_test_worlds import BOX_SIZE, START, make_scenario

pytestmark = pytest.mark.unit

HEIGHT = BOX_SIZE[2] / 2.0
STANDOFF, SPEED = 0.03, 0.05
MINUS_X_FACE, MINUS_Y_FACE = 2, 3  # pushing these faces moves the object along +x and +y


def push(face: int, distance: float, offset: float = 0.0, pose: PlanarPose = START) -> PushAction:
    """The push on `face` of the object at `pose`, `offset` along the face, along its inward
    normal."""
    poke = face_poke(pose, BOX_SIZE, face, 1.0, STANDOFF, HEIGHT, offset)
    return make_push(poke.contact_point, poke.normal, STANDOFF, distance, SPEED, HEIGHT)


@pytest.fixture(scope='module')
def pusher():
    with PokeWorld(make_scenario()) as world:
        yield PushSimulator(PokeSimulator(world))


@pytest.mark.parametrize('face, offset', [(MINUS_X_FACE, 0.0), (MINUS_Y_FACE, 0.0),
                                          (MINUS_Y_FACE, 0.02)])
def test_a_push_keeps_contact_and_moves_the_object_through_the_push_distance(pusher, face,
                                                                            offset):
    world, action = pusher.world, push(face, 0.08, offset)
    steps = []  # (hand's travel past the contact point, hand touching the object) per step

    def watch(_: float) -> None:
        hand = np.array(pb.getLinkState(world.arm.body, EE_LINK,
                                        physicsClientId=world.client)[4][:2])
        touching = bool(pb.getContactPoints(world.arm.body, world.object,
                                            physicsClientId=world.client))
        steps.append((float(np.dot(hand - action.contact_point, action.direction)), touching))

    outcome = pusher.simulate(START, action, watch)
    assert outcome.ok and not outcome.contact_lost, outcome.reason
    # The push phase: the hand from the contact point to the end of the push.
    phase = [touching for travel, touching in steps if 0.0 <= travel <= action.distance]
    gaps = ''.join('.' if touching else 'x' for touching in phase).split('.')
    assert len(phase) > 0.9 * action.distance / SPEED / world.time_step
    assert sum(phase) >= 0.99 * len(phase) and max(map(len, gaps)) <= 2  # at most 8 ms apart
    assert max(travel for travel, _ in steps) == pytest.approx(action.distance, abs=0.002)
    # The object went where the hand took it: the push distance along the push (and the
    # hand's front, which leads its point by about a centimetre), hardly sideways or turned.
    moved = np.subtract(outcome.final_pose.position(), START.position())
    along = float(np.dot(moved, action.direction))
    assert action.distance < along < action.distance + 0.02
    assert abs(action.direction[0] * moved[1] - action.direction[1] * moved[0]) < 0.005
    assert abs(outcome.final_pose.yaw - START.yaw) < math.radians(5.0)
    # Quasi-static: the push takes its length over its speed.
    assert outcome.sim_time >= (STANDOFF + action.distance) / SPEED


def test_a_push_beside_the_object_never_touches_it_and_has_lost_contact(pusher):
    action = push(MINUS_X_FACE, 0.06)
    beside = PushAction(contact_point=(action.contact_point[0], 0.15), direction=action.direction,
                        approach_point=(action.approach_point[0], 0.15),
                        distance=action.distance, speed=SPEED, height=HEIGHT)
    outcome = pusher.simulate(START, beside)
    assert outcome.contact_lost and not outcome.ok
    assert 'lost contact' in outcome.reason and outcome.fault is None
    assert outcome.final_pose.distance_to(START) < 1e-3


def test_a_push_past_the_arms_reach_is_refused_as_such(pusher):
    far = PlanarPose(0.72, 0.0, 0.0)
    outcome = pusher.simulate(far, push(MINUS_X_FACE, 0.14, pose=far))  # the hand to 0.815 m
    assert outcome.infeasibility is not None, 'reachable after all'
    assert outcome.infeasibility.kind is InfeasibleKind.PUSH_PATH_UNREACHABLE
    assert outcome.final_pose is None
    near = pusher.simulate(far, push(MINUS_X_FACE, 0.05, pose=far))  # the hand to 0.727 m
    assert near.ok, near.reason


def test_a_push_whose_hand_would_meet_an_obstacle_is_refused_before_it_moves():
    # A post beside the object's path: the object passes it, the hand's 20 cm wide body
    # sweeps into it 5 cm into the push.
    post = Box(center=(0.53, 0.10), size=(0.02, 0.02, 0.1))
    with PokeWorld(make_scenario(obstacles=(post,))) as world:
        pusher = PushSimulator(PokeSimulator(world))
        outcome = pusher.simulate(START, push(MINUS_X_FACE, 0.10))
        short = pusher.simulate(START, push(MINUS_X_FACE, 0.02))
    assert outcome.infeasibility is not None
    assert outcome.infeasibility.kind is InfeasibleKind.PUSH_PATH_COLLISION
    assert short.ok, short.reason


def test_an_executed_push_moves_the_object_like_the_rollout_in_honest_time():
    with PokeWorld(make_scenario(), robots='all') as world:
        pusher = PushSimulator(PokeSimulator(world))
        action = push(MINUS_Y_FACE, 0.10, offset=0.02)
        predicted = pusher.simulate(START, action)
        world.place_object(START)
        phases, step_times = [], []
        executed = pusher.execute(action, step_times.append, phases.append)
    assert executed.ok, executed.reason
    assert phases == ['MOVING', 'STRIKING', 'RETRACTING']
    assert executed.final_pose.distance_to(predicted.final_pose) < 0.005
    # The transfer, descent, push, back-off, lift and transfer back all take simulated time.
    assert executed.sim_time > predicted.sim_time + 1.0
    assert step_times[-1] == executed.sim_time


def test_a_reanchored_push_moves_the_object_the_same_way_relative_to_it(pusher):
    planned, observed = START, PlanarPose(0.47, 0.05, math.radians(30.0))
    action = push(MINUS_X_FACE, 0.08, offset=0.02)
    there, expected = reanchor(action, planned, observed), push(MINUS_X_FACE, 0.08, 0.02, observed)
    for got, want in ((there.contact_point, expected.contact_point),
                      (there.direction, expected.direction),
                      (there.approach_point, expected.approach_point)):
        assert got == pytest.approx(want, abs=1e-12)
    assert (there.distance, there.speed, there.height) == (action.distance, SPEED, HEIGHT)
    here = pusher.simulate(planned, action).final_pose
    moved = pusher.simulate(observed, there).final_pose
    # The same displacement in the object's frame, within 2 mm and 2 degrees (the arm meets
    # the object from another direction, in other joint configurations).
    turn = observed.yaw - planned.yaw
    dx, dy = here.x - planned.x, here.y - planned.y
    rigid = (observed.x + math.cos(turn) * dx - math.sin(turn) * dy,
             observed.y + math.sin(turn) * dx + math.cos(turn) * dy)
    assert math.dist(moved.position(), rigid) < 0.002
    assert abs((moved.yaw - observed.yaw) - (here.yaw - planned.yaw)) < math.radians(2.0)
