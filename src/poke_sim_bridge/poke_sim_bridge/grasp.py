"""Simulating one pick-and-place (the baseline planner's action) with robot 1's Panda.

The gripper: SPEC §7 gives a 10 cm opening; the Panda hand of pybullet_data opens its two
fingers 4 cm each, and its pads then stand 7.8 cm apart (measured: each reaches
FINGER_PAD_INSET past the centre at joint 0). For the duration of a pick-and-place each
finger's upper joint limit is raised (`changeDynamics(jointUpperLimit=...)`) to
`opening / 2 + FINGER_PAD_INSET`, so that the pads open exactly `opening` apart, and the two
fingers are coupled by a gear constraint, as the URDF's mimic joint (which PyBullet ignores)
and the real hand couple them. A grasp is refused (GRASP_TOO_WIDE) when the object's extent
across the fingers leaves less than `finger_clearance` on each side of it: S1's box (9 cm
across its narrow side) fits, S4's (11 cm) does not.

The sequence, all in simulated time, the arm under joint-position control (the poke
simulator's `move_joints`, at its transfer speed high above the table and its approach
speed near it and while carrying): from where the arm is, the fingers opening, to
`approach_height` above the grasp; down to the grasp (the fingers around the object at half
its height); close the fingers (position control, pressing with the URDF's 20 N each); lift
until the object's bottom is `lift_height` above the table; carry to above the place; down
until the object is `place_drop` above the table; open the fingers; up to `approach_height`
above the place; back to the stowed configuration; then the object is followed until it
rests. The object is held by the fingers' friction alone (no constraint fixes it to the
hand): it holds the 87 g box, which lands within a millimetre of its place. Every move is
checked as a poke's is (`poke.Contacts`): the arm touching the table or an obstacle, the
object touching an obstacle or robot 2.

Feasibility, checked before anything moves as a poke's IK is: the width across the fingers,
IK for every waypoint with the hand pointing down, and the open hand clear of the table and
the obstacles at the grasp; the infeasibility says which failed.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from poke_interfaces_py.domain import PickPlaceAction, PlanarPose
from poke_interfaces_py.outcome import InfeasibleKind, Infeasibility, PokeOutcome
from poke_sim_bridge.panda import FINGER_JOINTS, STOW_CONFIGURATION
from poke_sim_bridge.poke import PokeSimulator, StepHook

FINGER_PAD_INSET = 0.0011
"""m: how far each finger pad reaches past the hand's centre plane at joint 0 (measured)."""
FINGERTIP_BELOW_TARGET = 0.0083
"""m: the fingertips' lowest point below the grasp target (link 11; measured)."""
HAND_ABOVE_TARGET = 0.038
"""m: the hand's (link 8's) lowest point above the grasp target (measured)."""
FINGER_COUPLING_FORCE = 50.0
"""N: the most the gear constraint coupling the two fingers applies."""


@dataclass(frozen=True)
class GraspSettings:
    """The gripper and the pick-and-place motions; the arm's speeds are the poke simulator's
    (`PokeSettings`: approach near the table, transfer high above it)."""

    opening: float = 0.10  # m between the finger pads, fully open (SPEC §7)
    finger_clearance: float = 0.003  # m left on each side of the object by the open fingers
    finger_force: float = 20.0  # N, each finger (the URDF's effort limit)
    finger_speed: float = 0.2  # m/s, each finger (the URDF's velocity limit)
    finger_time: float = 0.5  # s for the fingers to close on the object or open from it
    approach_height: float = 0.10  # m above the grasp and the place where descents begin
    hand_clearance: float = 0.01  # m between the hand and the top of the object at the grasp
    table_clearance: float = 0.008  # m at least between the fingertips and the table
    place_drop: float = 0.002  # m above the table at which the object is released

    @property
    def finger_limit(self) -> float:
        """Joint travel of each finger at which the pads stand `opening` apart."""
        return self.opening / 2.0 + FINGER_PAD_INSET


@dataclass(frozen=True)
class GraspPath:
    """The arm's configurations of one pick-and-place, in the order it passes them."""

    above_grasp: np.ndarray
    grasp: np.ndarray
    lift: np.ndarray
    above_place: np.ndarray
    place: np.ndarray
    retreat: np.ndarray


def width_across(size: tuple[float, ...], object_yaw: float, hand_yaw: float) -> float:
    """The object's extent (m) along the fingers' closing axis, the hand's y axis: with the
    hand pointing down at `hand_yaw`, that axis is at hand_yaw - pi/2."""
    relative = hand_yaw - math.pi / 2.0 - object_yaw
    return abs(math.cos(relative)) * size[0] + abs(math.sin(relative)) * size[1]


class PickPlaceSimulator:
    """Runs pick-and-places in the world of a `PokeSimulator`, with its moves and checks."""

    def __init__(self, moves: PokeSimulator, settings: GraspSettings = GraspSettings()) -> None:
        self.moves = moves
        self.world = moves.world
        self.settings = settings

    def grasp_height(self) -> float:
        """Height of the grasp target when the fingers hold the object: at half its height,
        higher if the hand would come within `hand_clearance` of its top, and the fingertips
        at least `table_clearance` above the table."""
        height, s = self.world.scenario.object.size[2], self.settings
        return max(height / 2.0, height + s.hand_clearance - HAND_ABOVE_TARGET,
                   FINGERTIP_BELOW_TARGET + s.table_clearance)

    def path(self, action: PickPlaceAction) -> GraspPath | Infeasibility:
        """The arm's configurations for `action`, the object resting at its grasp pose, or
        why it cannot be done. Teleports the arm (IK, collision checks)."""
        s, arm = self.settings, self.world.arm
        size = self.world.scenario.object.size
        width = width_across(size, action.grasp_pose.yaw, action.grasp_yaw)
        if width > s.opening - 2.0 * s.finger_clearance:
            return Infeasibility(
                InfeasibleKind.GRASP_TOO_WIDE,
                f'the object is {100 * width:.1f} cm across the fingers, too wide for the '
                f'{100 * s.opening:.0f} cm gripper opening')
        z = self.grasp_height()
        grasp, place = action.grasp_pose, action.place_pose
        lift = z + action.lift_height
        q_grasp = arm.solve_ik(np.array([grasp.x, grasp.y, z]), action.grasp_yaw)
        q_above = None if q_grasp is None else arm.solve_ik(
            np.array([grasp.x, grasp.y, z + s.approach_height]), action.grasp_yaw, seed=q_grasp)
        q_lift = None if q_grasp is None else arm.solve_ik(
            np.array([grasp.x, grasp.y, lift]), action.grasp_yaw, seed=q_grasp)
        if q_grasp is None or q_above is None or q_lift is None:
            return Infeasibility(InfeasibleKind.GRASP_UNREACHABLE,
                                 f'the grasp at ({grasp.x:.3f}, {grasp.y:.3f}) is out of '
                                 'reach (IK failed)')
        if self._hand_in_collision(q_grasp):
            return Infeasibility(InfeasibleKind.GRASP_COLLISION,
                                 'the open hand collides with the table or an obstacle at '
                                 'the grasp')
        yaw = action.place_hand_yaw
        q_place = arm.solve_ik(np.array([place.x, place.y, z + s.place_drop]), yaw)
        q_over = None if q_place is None else arm.solve_ik(
            np.array([place.x, place.y, lift]), yaw, seed=q_place)
        q_retreat = None if q_place is None else arm.solve_ik(
            np.array([place.x, place.y, z + s.approach_height]), yaw, seed=q_place)
        if q_place is None or q_over is None or q_retreat is None:
            return Infeasibility(InfeasibleKind.PLACE_UNREACHABLE,
                                 f'the place at ({place.x:.3f}, {place.y:.3f}) is out of '
                                 'reach (IK failed)')
        return GraspPath(q_above, q_grasp, q_lift, q_over, q_place, q_retreat)

    def simulate(self, start: PlanarPose, action: PickPlaceAction,
                 on_step: StepHook | None = None) -> PokeOutcome:
        """The pick-and-place of the object resting at `start`, the arm starting stowed (a
        planner's rollout: the whole motion, as `execute` makes it)."""
        self.world.place_object(start)
        self.world.arm.stow()
        return self.execute(action, on_step)

    def execute(self, action: PickPlaceAction, on_step: StepHook | None = None) -> PokeOutcome:
        """Carry out `action` on the world as it is, from where the arm is (the table
        benchmark's run: the nodes carry pokes only); `on_step` is called after every
        physics step with the simulated seconds since it began."""
        arm = self.world.arm
        resting = arm.configuration()  # IK queries teleport the arm: put it back afterwards
        path = self.path(action)
        arm.set_configuration(resting)
        if isinstance(path, Infeasibility):
            return PokeOutcome.infeasible(path)
        with self._gripper():
            return self._run(path, on_step)

    def _run(self, path: GraspPath, on_step: StepHook | None) -> PokeOutcome:
        """The motions of `path`, their contacts checked; the object followed to rest."""
        world, arm, s = self.world, self.world.arm, self.settings
        moves, speeds = self.moves, self.moves.settings
        contacts = moves.contacts()

        def step(sim_time: float) -> None:
            contacts.update()
            if on_step is not None:
                on_step(sim_time)

        arm.command_fingers(s.finger_limit, s.finger_force, s.finger_speed)
        sim_time = moves.move_joints(path.above_grasp, speeds.transfer_speed_fraction, 0.0, step)
        sim_time = moves.move_joints(path.grasp, speeds.approach_speed_fraction, sim_time, step)
        sim_time = self._fingers(0.0, path.grasp, sim_time, step)
        for target in (path.lift, path.above_place, path.place):
            sim_time = moves.move_joints(target, speeds.approach_speed_fraction, sim_time, step)
        sim_time = self._fingers(s.finger_limit, path.place, sim_time, step)
        sim_time = moves.move_joints(path.retreat, speeds.approach_speed_fraction, sim_time,
                                     step)
        arm.command_fingers(0.0, s.finger_force, s.finger_speed)
        sim_time = moves.move_joints(STOW_CONFIGURATION, speeds.transfer_speed_fraction,
                                     sim_time, step)
        sim_time, off_table, tipped = moves.slide(sim_time, contacts, on_step,
                                                  stop_at_object_contact=False)
        return PokeOutcome(final_pose=world.object_pose(), sim_time=sim_time,
                           off_table=off_table, tipped=tipped,
                           arm_collision=contacts.arm_collision,
                           object_collision=contacts.object_collision)

    @contextmanager
    def _gripper(self) -> Iterator[None]:
        """The 10 cm gripper for the duration of one pick-and-place: the fingers' limit
        raised to `finger_limit`, and the two fingers coupled by a gear constraint
        (uncoupled, each pressing with its own motor, the object shifted from one finger to
        the other in the grip, 5 mm off centre). Afterwards the URDF's limit again."""
        world, arm = self.world, self.world.arm
        arm.set_finger_limit(self.settings.finger_limit)
        gear = pb.createConstraint(arm.body, FINGER_JOINTS[0], arm.body, FINGER_JOINTS[1],
                                   pb.JOINT_GEAR, [1.0, 0.0, 0.0], [0.0, 0.0, 0.0],
                                   [0.0, 0.0, 0.0], physicsClientId=world.client)
        pb.changeConstraint(gear, gearRatio=-1.0, maxForce=FINGER_COUPLING_FORCE,
                            physicsClientId=world.client)
        try:
            yield
        finally:
            pb.removeConstraint(gear, physicsClientId=world.client)
            arm.set_finger_limit(arm.finger_upper_limit)

    def _fingers(self, position: float, hold: np.ndarray, sim_time: float,
                 on_step: StepHook) -> float:
        """Move the fingers to `position` (closing on the object stops them) while the arm
        holds `hold`, for `finger_time`."""
        s, world, arm = self.settings, self.world, self.world.arm
        arm.command_fingers(position, s.finger_force, s.finger_speed)
        arm.command_positions(hold)
        end = sim_time + s.finger_time
        while sim_time < end:
            world.step()
            sim_time += world.time_step
            on_step(sim_time)
        return sim_time

    def _hand_in_collision(self, q: np.ndarray) -> bool:
        """Whether the arm at `q`, fingers open, touches the table or an obstacle (robot 2
        and the object excepted: the fingers are around it)."""
        world, arm = self.world, self.world.arm
        arm.set_configuration(q)
        arm.set_fingers(self.settings.finger_limit)
        pb.performCollisionDetection(physicsClientId=world.client)
        return world.touching(arm.body, frozenset([world.table, *world.obstacles]))
