"""Simulating one quasi-static push (the push baseline, Zito et al. 2012): path check, push
with contact kept, retreat.

A push (`PushAction`) keeps the hand on the object: the hand comes down at the approach
point, moves in a straight line along the push direction at the push speed until it is the
push distance past the contact point, stops (the object stops with it: at 5 cm/s on μ 0.3 a
box let go would slide 0.4 mm), backs off the approach's standoff and lifts away.

Feasibility, the whole path of the hand (`PushSimulator.path`): IK, hand pointing down with
its yaw along the push, at the approach point and at waypoints every `waypoint_spacing` to the
end point, at the backed-off point and above the approach and backed-off points (the descent
and the lift); every one of those configurations free of the table and the obstacles (the
approach and the one above it also of the object), and so are `line_checks` configurations
inside each joint-space line of the descent and the retreat; consecutive waypoints less than
`max_joint_step` apart in every joint (a larger step is IK changing branch: the hand would
leave the line between them), and the joint speeds of the push within the URDF limits.

Push: joint-position control along the waypoints, timed so that the hand moves at the push
speed, then held for the settle time. Contact is kept if the hand touches the object from its
first touch to the end with no gap longer than `max_contact_gap_s`; a push that never touches
it, or lets go, has lost contact. A rollout (`simulate`) starts the arm at rest at the
approach configuration and stows it after the push; `execute` moves the arm as the hardware
would (transfer, descent, push, back-off, lift, transfer back), with the arm's contacts
tracked from the descent to the lift. The arm's moves, the contact book-keeping and the rest
test are the poke simulator's (`PokeSimulator`, whose world this shares).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PushAction
from poke_interfaces_py.outcome import InfeasibleKind, Infeasibility, PokeOutcome
from poke_sim_bridge.panda import STOW_CONFIGURATION
from poke_sim_bridge.poke import Contacts, PhaseHook, PokeSimulator, StepHook


@dataclass(frozen=True)
class PushSimSettings:
    """How a push's path is checked and how contact is judged."""

    waypoint_spacing: float = 0.01  # m between the IK waypoints of the push
    max_joint_step: float = 0.15  # rad: largest joint change between two waypoints
    line_checks: int = 3  # collision checks inside each joint-space line of descent, retreat
    max_contact_gap_s: float = 0.1  # longest time without hand-object contact after first touch


@dataclass(frozen=True)
class PushPath:
    """The arm configurations of a push: above the approach point, at it and at the waypoints
    to the end point (`waypoints[0]` is the approach), backed off, and above that; and the
    worst joint-speed ratio of the push."""

    above: np.ndarray
    waypoints: tuple[np.ndarray, ...]
    back: np.ndarray
    lift: np.ndarray
    joint_speed_ratio: float


class PushSimulator:
    """Runs pushes in the world of `arm` (a poke simulator: its arm moves, contact records and
    rest test serve pushes too); each `simulate` starts from the given resting pose."""

    def __init__(self, arm: PokeSimulator, settings: PushSimSettings = PushSimSettings()) -> None:
        self.arm = arm
        self.world = arm.world
        self.settings = settings

    def path(self, action: PushAction) -> PushPath | Infeasibility:
        """The arm configurations along `action` with the object where it is now, or why the
        arm cannot make the push (see the module docstring)."""
        arm, s = self.world.arm, self.settings
        yaw, height = action.direction_yaw, action.height
        approach = np.array([*action.approach_point, height])
        direction = np.array([*action.direction, 0.0])
        length = _length(action)
        steps = max(1, math.ceil(length / s.waypoint_spacing))
        q = arm.solve_ik(approach, yaw)
        if q is None:
            return Infeasibility(InfeasibleKind.PUSH_START_UNREACHABLE,
                                 'the approach point of the push is out of reach (IK failed)')
        if self.arm.arm_in_collision(q):
            return Infeasibility(InfeasibleKind.PUSH_START_COLLISION,
                                 'the arm collides at the approach point of the push')
        waypoints = [q]
        for i in range(1, steps + 1):
            q = arm.solve_ik(approach + (length * i / steps) * direction, yaw, seed=waypoints[-1])
            if q is None or np.max(np.abs(q - waypoints[-1])) > s.max_joint_step:
                return Infeasibility(InfeasibleKind.PUSH_PATH_UNREACHABLE,
                                     f'the push leaves the arm\'s reach {length * i / steps:.3f} m '
                                     'past its approach point (IK failed or changed branch)')
            if self.arm.arm_in_collision(q, ignore_object=True):
                return Infeasibility(InfeasibleKind.PUSH_PATH_COLLISION,
                                     f'the arm collides {length * i / steps:.3f} m past the '
                                     'approach point of the push')
            waypoints.append(q)
        standoff = float(np.linalg.norm(np.array(action.approach_point)
                                        - np.array(action.contact_point)))
        rise = np.array([0.0, 0.0, self.arm.settings.approach_height])
        back_point = approach + (length - standoff) * direction
        above = arm.solve_ik(approach + rise, yaw, seed=waypoints[0])
        back = arm.solve_ik(back_point, yaw, seed=waypoints[-1])
        lift = None if back is None else arm.solve_ik(back_point + rise, yaw, seed=back)
        if above is None or lift is None:
            return Infeasibility(InfeasibleKind.NO_APPROACH,
                                 'no approach from above the approach point, or no retreat '
                                 'after the push (IK failed)')
        lines = ((waypoints[0], above, False), (waypoints[-1], back, True), (back, lift, True))
        if any(self._line_collides(start, end, ignore_object)
               for start, end, ignore_object in lines):
            return Infeasibility(InfeasibleKind.PUSH_PATH_COLLISION,
                                 'the arm collides on the way down to the push or on the '
                                 'retreat after it')
        step_time = (length / steps) / action.speed
        speeds = np.abs(np.diff(np.array(waypoints), axis=0)) / step_time
        ratio = float(np.max(speeds / arm.velocity_limits))
        if ratio > 1.0:
            return Infeasibility(InfeasibleKind.JOINT_VELOCITY_LIMITS,
                                 f'joint velocity limits exceeded by {ratio:.2f}x along the push '
                                 f'at {action.speed:.3f} m/s')
        return PushPath(above, tuple(waypoints), back, lift, ratio)

    def simulate(self, start: PlanarPose, action: PushAction,
                 on_step: StepHook | None = None) -> PokeOutcome:
        """Push the object resting at `start` with `action` and let it settle (a rollout)."""
        world = self.world
        world.place_object(start)
        path = self.path(action)
        if isinstance(path, Infeasibility):
            world.arm.stow()
            return PokeOutcome.infeasible(path)
        world.arm.set_configuration(path.waypoints[0])
        contacts = self.arm.contacts()
        sim_time, contact_lost, lost = self._push(action, path, 0.0, contacts, on_step,
                                                  stop_at_failure=True)
        world.arm.stow()
        off_table, tipped = lost
        if not (contacts.any or contact_lost or off_table or tipped):
            sim_time, off_table, tipped = self.arm.slide(sim_time, contacts, on_step)
        return self._outcome(sim_time, contacts, contact_lost, off_table, tipped, path)

    def execute(self, action: PushAction, on_step: StepHook | None = None,
                on_phase: PhaseHook | None = None) -> PokeOutcome:
        """Carry out `action` on the world as it is, the way the hardware would: from where
        the arm is to above the approach point, down, the push, back off, up and back to the
        stowed configuration, then the object settles. `on_phase` hears 'MOVING',
        'STRIKING' (the push) and 'RETRACTING'."""
        arm = self.world.arm
        with arm.kept_still():
            path = self.path(action)
        if isinstance(path, Infeasibility):
            return PokeOutcome.infeasible(path)
        notify = on_phase or (lambda phase: None)
        s = self.arm.settings
        notify('MOVING')
        sim_time = self.arm.move_joints(path.above, s.transfer_speed_fraction, 0.0, on_step)
        contacts = self.arm.contacts()
        sim_time = self.arm.move_joints(path.waypoints[0], s.approach_speed_fraction, sim_time,
                                        on_step, contacts=contacts)
        notify('STRIKING')
        sim_time, contact_lost, (off_table, tipped) = self._push(
            action, path, sim_time, contacts, on_step, stop_at_failure=False)
        notify('RETRACTING')
        for target in (path.back, path.lift):
            sim_time = self.arm.move_joints(target, s.approach_speed_fraction, sim_time,
                                            on_step, contacts=contacts)
        sim_time = self.arm.move_joints(STOW_CONFIGURATION, s.transfer_speed_fraction, sim_time,
                                        on_step)
        if not (off_table or tipped):
            sim_time, off_table, tipped = self.arm.slide(sim_time, contacts, on_step,
                                                         stop_at_object_contact=False)
        return self._outcome(sim_time, contacts, contact_lost, off_table, tipped, path)

    def _push(self, action: PushAction, path: PushPath, sim_time: float, contacts: Contacts,
              on_step: StepHook | None,
              stop_at_failure: bool) -> tuple[float, bool, tuple[bool, bool]]:
        """The push along `path` from the approach configuration, from `sim_time`: (sim time
        at its end, contact lost, (object off the table, tipped)). The object leaving the
        table or tipping ends it; with `stop_at_failure` (a rollout, rejected anyway) so do an
        arm collision, the object touching an obstacle and a lost contact."""
        world, arm = self.world, self.world.arm
        waypoints = np.array(path.waypoints)
        segments = len(waypoints) - 1
        duration = _length(action) / action.speed
        hand = frozenset([world.object])
        elapsed, touched, last_touch, contact_lost = 0.0, False, 0.0, False
        lost = (False, False)
        while elapsed < duration + self.arm.settings.settle_time:
            where = min(1.0, elapsed / duration) * segments
            i = min(int(where), segments - 1)
            arm.command_positions(waypoints[i] + (where - i) * (waypoints[i + 1] - waypoints[i]))
            world.step()
            elapsed += world.time_step
            if on_step is not None:
                on_step(sim_time + elapsed)
            contacts.update()
            if world.touching(arm.body, hand):
                touched, last_touch = True, elapsed
            elif touched and elapsed - last_touch > self.settings.max_contact_gap_s:
                contact_lost = True
            lost = self.arm.object_lost()
            if any(lost) or (stop_at_failure and (contacts.any or contact_lost)):
                break
        return sim_time + elapsed, contact_lost or not touched, lost

    def _line_collides(self, start: np.ndarray, end: np.ndarray, ignore_object: bool) -> bool:
        """Whether the arm collides at `end` or at any of `line_checks` configurations inside
        the joint-space line to it from `start` (the path the execution's move follows)."""
        checks = self.settings.line_checks
        return any(self.arm.arm_in_collision(start + (k / (checks + 1)) * (end - start),
                                             ignore_object)
                   for k in range(1, checks + 2))

    def _outcome(self, sim_time: float, contacts: Contacts, contact_lost: bool, off_table: bool,
                 tipped: bool, path: PushPath) -> PokeOutcome:
        return PokeOutcome(final_pose=self.world.object_pose(), sim_time=sim_time,
                           off_table=off_table, tipped=tipped,
                           arm_collision=contacts.arm_collision,
                           object_collision=contacts.object_collision,
                           joint_speed_ratio=path.joint_speed_ratio, contact_lost=contact_lost)


def _length(action: PushAction) -> float:
    """How far the hand moves from the approach point to the end point (m)."""
    return float(np.dot(np.subtract(action.end_point, action.approach_point), action.direction))
