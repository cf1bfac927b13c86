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
speed near it and while carrying; the hand's vertical moves follow a straight line, `Line`):
from where the arm is, the fingers opening, to `approach_height` above the grasp; down to
the grasp (the fingers around the object at half its height); close the fingers (position
control, pressing with the URDF's 20 N each); lift until the object's bottom is
`lift_height` above the table; carry to above the place; down until the object is
`place_drop` above the table; open the fingers; up to `approach_height` above the place;
back to the stowed configuration; then the object is followed until it rests. The object is held by the fingers' friction alone (no constraint fixes it to the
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
STRAIGHT_STEP = 0.02
"""m between the configurations of a vertical move (`Line`)."""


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


Line = tuple[np.ndarray, ...]
"""Configurations along a straight line of the hand, STRAIGHT_STEP apart, the last at its
end: a joint-space move between two far configurations strays from the line (4.5 mm over a
10 cm descent: enough for a finger to land on the box instead of beside it)."""


@dataclass(frozen=True)
class GraspPath:
    """The arm's configurations of one pick-and-place, in the order it passes them; a
    vertical move is a line of configurations (`Line`) the hand follows."""

    above_grasp: np.ndarray
    descent: Line
    lift: Line
    above_place: np.ndarray
    lowering: Line
    retreat: Line


def _up(height: float) -> np.ndarray:
    return np.array([0.0, 0.0, height])


def _end(line: Line | None) -> np.ndarray | None:
    """The last configuration of `line` (None without a line)."""
    return None if line is None else line[-1]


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
        at_grasp, at_place = np.array([grasp.x, grasp.y, z]), np.array([place.x, place.y, z])
        above, carried = s.approach_height, action.lift_height
        q_above = arm.solve_ik(at_grasp + _up(above), action.grasp_yaw)
        descent = self._line(q_above, at_grasp + _up(above), at_grasp, action.grasp_yaw)
        lift = self._line(_end(descent), at_grasp, at_grasp + _up(carried),
                          action.grasp_yaw)
        if lift is None:
            return Infeasibility(InfeasibleKind.GRASP_UNREACHABLE,
                                 f'the grasp at ({grasp.x:.3f}, {grasp.y:.3f}) is out of '
                                 'reach (IK failed)')
        if self._hand_in_collision(descent[-1]):
            return Infeasibility(InfeasibleKind.GRASP_COLLISION,
                                 'the open hand collides with the table or an obstacle at '
                                 'the grasp')
        yaw, down = action.place_hand_yaw, at_place + _up(s.place_drop)
        q_over = arm.solve_ik(at_place + _up(carried), yaw)
        lowering = self._line(q_over, at_place + _up(carried), down, yaw)
        retreat = self._line(_end(lowering), down, at_place + _up(above), yaw)
        if retreat is None:
            return Infeasibility(InfeasibleKind.PLACE_UNREACHABLE,
                                 f'the place at ({place.x:.3f}, {place.y:.3f}) is out of '
                                 'reach (IK failed)')
        return GraspPath(q_above, descent, lift, q_over, lowering, retreat)

    def _line(self, seed: np.ndarray | None, start: np.ndarray, end: np.ndarray,
              yaw: float) -> Line | None:
        """The configurations along the hand's straight line from `start` (where the arm is
        at `seed`) to `end`, each seeded with the one before; None if `seed` is (the line
        has no start) or a point of it is out of reach."""
        count = max(1, math.ceil(float(np.linalg.norm(end - start)) / STRAIGHT_STEP))
        line = []
        for k in range(1, count + 1):
            if seed is None:
                return None
            seed = self.world.arm.solve_ik(start + (k / count) * (end - start), yaw, seed=seed)
            line.append(seed)
        return None if seed is None else tuple(line)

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
        with self.world.arm.kept_still():
            path = self.path(action)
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

        def along(line: Line, fraction: float, sim_time: float) -> float:
            return moves.move_joints(line[-1], fraction, sim_time, step, via=line[:-1])

        near, far = speeds.approach_speed_fraction, speeds.transfer_speed_fraction
        arm.command_fingers(s.finger_limit, s.finger_force, s.finger_speed)
        sim_time = moves.move_joints(path.above_grasp, far, 0.0, step)
        sim_time = along(path.descent, near, sim_time)
        sim_time = self._fingers(0.0, path.descent[-1], sim_time, step)
        sim_time = along(path.lift, near, sim_time)
        sim_time = moves.move_joints(path.above_place, near, sim_time, step)
        sim_time = along(path.lowering, near, sim_time)
        sim_time = self._fingers(s.finger_limit, path.lowering[-1], sim_time, step)
        sim_time = along(path.retreat, near, sim_time)
        arm.command_fingers(0.0, s.finger_force, s.finger_speed)
        sim_time = moves.move_joints(STOW_CONFIGURATION, far, sim_time, step)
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
