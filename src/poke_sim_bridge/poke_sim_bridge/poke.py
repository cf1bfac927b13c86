"""Simulating one poke the paper's way: feasibility filter, strike, free slide to rest.

Feasibility: IK for the striking configuration (hand pointing down at the striking point,
yaw along the strike direction), the contact configuration reached from it, both free of
collisions, IK for the approach above the striking point and the lift after the strike (the
driver's moves), and the joint velocities J^+ v_EE within the URDF limits at both. Strike: the
arm starts at rest at the striking configuration and moves along the strike direction under
joint-velocity control until the end effector is `follow_through` past the contact point;
then it retracts (teleported to its stowed configuration: in a rollout only the object's
motion matters) and the object slides until it is at rest.

The arm's joint-space moves, the contact record, the rest test and the collision check at a
configuration are public: the push simulator (`poke_sim_bridge.push`) shares them.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.outcome import InfeasibleKind, Infeasibility, PokeOutcome
from poke_sim_bridge.panda import ARM_JOINTS, STOW_CONFIGURATION
from poke_sim_bridge.world import RESTING_CONTACT_DISTANCE, PokeWorld

# Contacts whose arm configurations are remembered: more than one extension's candidates.
CONFIGURATION_CACHE_SIZE = 64
# m: an object resting against an obstacle has left it once this far from it (Contacts); the
# planner's obstacle clearance.
LEAVING_DISTANCE = 0.005


@dataclass(frozen=True)
class PokeSettings:
    """Strike and slide settings. "At rest" follows SPEC §4: < 1 mm/s and < 0.01 rad/s."""

    follow_through: float = 0.01
    max_strike_time: float = 0.5
    max_slide_time: float = 4.0
    rest_linear_speed: float = 1e-3
    rest_yaw_rate: float = 0.01
    max_tilt: float = math.radians(20.0)
    # The strike is a few centimetres long: the Jacobian barely changes between steps.
    jacobian_update_steps: int = 4
    # Execution only (`PokeSimulator.execute`): joint-space moves before and after the strike,
    # each a straight line in joint space whose slowest joint runs at a fraction of its
    # velocity limit, then held for `settle_time` so the position controller catches up.
    # The descent from `approach_height` above the striking point and the lift after the
    # strike run at `approach_speed_fraction` (near the table and the obstacles, where the
    # arm's lag behind its targets matters: at 0.75 and 1.0 it touched the table); the
    # transfers between the stowed configuration and those points, high above the table, at
    # `transfer_speed_fraction`.
    approach_height: float = 0.12
    approach_speed_fraction: float = 0.5
    transfer_speed_fraction: float = 1.0
    settle_time: float = 0.1


@dataclass(frozen=True)
class StrikeConfigurations:
    """Arm configurations at the striking and contact points, and the worst joint-speed ratio;
    and those above the striking point and after the lift (the driver's approach and
    retreat: a poke without them is infeasible, in rollouts too)."""

    strike: np.ndarray
    contact: np.ndarray
    joint_speed_ratio: float
    above: np.ndarray
    lift: np.ndarray


ArmPath = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""Striking, contact, above-the-striking-point and lift configurations."""


class Contacts:
    """What a poke's arm and object have touched so far. An obstacle the object rests against
    when the poke begins is no collision until the object has moved LEAVING_DISTANCE away
    from it (a strike that slides the object along a wall it was left against, or turns it
    away from it, rattles against the wall on the way): after that it is an obstacle like any
    other. Without this, an object that came to rest against an obstacle could never be
    poked again (S3: every rollout from it was rejected, and the plan failed with "every node
    of the tree failed to extend"); where it ends against the obstacle, the planner's
    clearance check still rejects the pose."""

    def __init__(self, world: PokeWorld, arm_obstacles: frozenset[int],
                 object_obstacles: frozenset[int]) -> None:
        self._world = world
        self._arm_obstacles, self._object_obstacles = arm_obstacles, object_obstacles
        self._resting = world.within(world.object, object_obstacles, RESTING_CONTACT_DISTANCE)
        self.arm_collision = self.object_collision = False

    def update(self, arm: bool = True) -> None:
        """Take in the contacts of the last step (the arm's too, with `arm`)."""
        world = self._world
        if arm and world.touching(world.arm.body, self._arm_obstacles):
            self.arm_collision = True
        if self._resting:
            self._resting = world.within(world.object, self._resting, LEAVING_DISTANCE)
        if world.touched(world.object, self._object_obstacles) - self._resting:
            self.object_collision = True

    @property
    def any(self) -> bool:
        return self.arm_collision or self.object_collision


StepHook = Callable[[float], None]
"""Called after every physics step with the simulated seconds since the poke began."""
PhaseHook = Callable[[str], None]


class PokeSimulator:
    """Runs pokes in one `PokeWorld`; each call starts from the given resting pose."""

    def __init__(self, world: PokeWorld, settings: PokeSettings = PokeSettings()) -> None:
        self.world = world
        self.settings = settings
        self._arm_obstacles = frozenset([world.table, *world.obstacles])
        self._object_obstacles = frozenset([*world.obstacles, *(a.body for a in world.arms[1:])])
        # Arm configurations (or why there are none) per (object pose, contact): the planner
        # asks for the fastest feasible speed of every contact point before simulating any.
        self._configurations: OrderedDict[tuple, tuple[np.ndarray, np.ndarray] | Infeasibility] = \
            OrderedDict()

    def strike_configurations(self, action: PokeAction) -> StrikeConfigurations | Infeasibility:
        """The arm configurations for `action` at the object's current pose, or why it is infeasible.

        IK and collision checks do not depend on the speed, so they are cached per contact
        (the planner tries several speeds at each contour point); the joint-speed check is not.
        """
        configs = self._cached_arm_configurations(action)
        if isinstance(configs, Infeasibility):
            return configs
        ratio, joint, where = self._joint_speed_ratio(configs, action.direction, action.speed)
        if ratio > 1.0:
            limit = self.world.arm.velocity_limits[joint]
            return Infeasibility(InfeasibleKind.JOINT_VELOCITY_LIMITS,
                                 f'joint velocity limits exceeded: joint {joint + 1} needs '
                                 f'{ratio * limit:.2f} rad/s at the {where} point '
                                 f'(limit {limit:.3f} rad/s) for {action.speed:.2f} m/s',
                                 max_speed=action.speed / ratio)
        strike, contact, above, lift = configs
        return StrikeConfigurations(strike, contact, ratio, above, lift)

    def max_speed(self, start: PlanarPose, action: PokeAction) -> float | Infeasibility:
        """The fastest end-effector speed (m/s) within the joint velocity limits for this poke
        from `start`, or why it is infeasible at any speed. Joint speeds scale linearly with
        the end-effector speed, so one evaluation at 1 m/s gives the limit."""
        self.world.place_object(start)
        unit = PokeAction(action.contact_point, action.normal, action.striking_point, 1.0,
                          action.height)
        configs = self.strike_configurations(unit)
        if isinstance(configs, Infeasibility) and not configs.kind.depends_on_speed:
            return configs
        ratio, _, _ = self._joint_speed_ratio(self._cached_arm_configurations(unit),
                                              unit.direction, 1.0)
        return 1.0 / ratio

    def _cached_arm_configurations(self, action: PokeAction) -> ArmPath | Infeasibility:
        """`_arm_configurations`, remembered for the last CONFIGURATION_CACHE_SIZE contacts."""
        key = (self.world.object_pose(), action.contact_point, action.normal,
               action.striking_point, action.height)
        cache = self._configurations
        if key in cache:
            cache.move_to_end(key)
        else:
            cache[key] = self._arm_configurations(action)
            if len(cache) > CONFIGURATION_CACHE_SIZE:
                cache.popitem(last=False)
        return cache[key]

    def _joint_speed_ratio(self, configs: ArmPath, direction: tuple,
                           speed: float) -> tuple[float, int, str]:
        """Worst |qd_i| / limit_i over the striking and contact configurations, its joint and where."""
        arm = self.world.arm
        velocity = speed * np.array([*direction, 0.0])
        worst = (0.0, 0, 'striking')
        for where, q in zip(('striking', 'contact'), configs[:2]):
            ratios = np.abs(arm.joint_velocities_for(q, velocity)) / arm.velocity_limits
            joint = int(np.argmax(ratios))
            worst = max(worst, (float(ratios[joint]), joint, where))
        return worst

    def _arm_configurations(self, action: PokeAction) -> ArmPath | Infeasibility:
        """IK for the striking and contact points, both collision-free, and for the approach
        above the striking point and the lift after the strike; or the reason not."""
        arm = self.world.arm
        yaw = action.direction_yaw
        q_strike = arm.solve_ik(np.array([*action.striking_point, action.height]), yaw)
        if q_strike is None:
            return Infeasibility(InfeasibleKind.STRIKING_POINT_UNREACHABLE,
                                 'striking point is out of reach (IK failed)')
        touched = self.arm_touches(q_strike)
        if touched is not None:
            return Infeasibility(InfeasibleKind.STRIKING_POINT_COLLISION,
                                 f'arm collides with {touched} at the striking configuration')
        q_contact = arm.solve_ik(np.array([*action.contact_point, action.height]), yaw,
                                 seed=q_strike)
        if q_contact is None:
            return Infeasibility(InfeasibleKind.CONTACT_POINT_UNREACHABLE,
                                 'contact point is out of reach (IK failed)')
        touched = self.arm_touches(q_contact, ignore_object=True)
        if touched is not None:
            return Infeasibility(InfeasibleKind.CONTACT_POINT_COLLISION,
                                 f'arm collides with {touched} at the contact configuration')
        # The arm comes down onto the striking point and lifts away after the strike
        # (`execute`): a rollout without those configurations planned pokes the driver then
        # refused, and the replan from the same pose planned them again (two nominal S5 goals
        # of a disturbed run ended at the replan limit so).
        rise = np.array([0.0, 0.0, self.settings.approach_height])
        end = np.array([*action.contact_point, action.height]) + \
            self.settings.follow_through * np.array([*action.direction, 0.0])
        q_above = arm.solve_ik(np.array([*action.striking_point, action.height]) + rise, yaw,
                               seed=q_strike)
        q_lift = arm.solve_ik(end + rise, yaw, seed=q_contact)
        if q_above is None or q_lift is None:
            return Infeasibility(InfeasibleKind.NO_APPROACH,
                                 'no approach from above the striking point, or no lift after '
                                 'the strike (IK failed)')
        return q_strike, q_contact, q_above, q_lift

    def simulate(self, start: PlanarPose, action: PokeAction,
                 on_step: StepHook | None = None, follow_contacts: bool = False) -> PokeOutcome:
        """Poke the object resting at `start` with `action` and let it slide to rest.

        A rollout stops where the object first touches an obstacle (a plan never uses such a
        poke); with `follow_contacts` the object slides on through the contact to rest, as an
        executed poke's does (what the estimator compares with where it was seen to rest).
        An arm collision stops either."""
        world = self.world
        world.place_object(start)
        configs = self.strike_configurations(action)
        if isinstance(configs, Infeasibility):
            world.arm.stow()
            return PokeOutcome.infeasible(configs)
        world.arm.set_configuration(configs.strike)
        contacts = self.contacts()
        stop = not follow_contacts
        sim_time = self._strike(action, 0.0, contacts, on_step, stop_at_object_contact=stop)
        world.arm.stow()
        off_table = tipped = False
        if not (contacts.arm_collision or (stop and contacts.object_collision)):
            sim_time, off_table, tipped = self.slide(sim_time, contacts, on_step,
                                                     stop_at_object_contact=stop)
        return PokeOutcome(final_pose=world.object_pose(), sim_time=sim_time,
                           off_table=off_table, tipped=tipped,
                           arm_collision=contacts.arm_collision,
                           object_collision=contacts.object_collision,
                           joint_speed_ratio=configs.joint_speed_ratio)

    def execute(self, action: PokeAction, on_step: StepHook | None = None,
                on_phase: PhaseHook | None = None) -> PokeOutcome:
        """Carry out `action` on the world as it is, the way the hardware would.

        Unlike `simulate`, nothing is teleported: the arm moves in joint space (at
        `approach_speed_fraction` of its velocity limits) from where it is to above the
        striking point and down to it, strikes, lifts away and returns to its stowed
        configuration while the object slides to rest. `on_phase` hears 'MOVING',
        'STRIKING' and 'RETRACTING'; `on_step` is called after every physics step.
        """
        world, arm = self.world, self.world.arm
        with arm.kept_still():
            configs = self._execution_configurations(action)
        if isinstance(configs, Infeasibility):
            return PokeOutcome.infeasible(configs)
        notify = on_phase or (lambda phase: None)
        notify('MOVING')
        s = self.settings
        sim_time = self.move_joints(configs.above, s.transfer_speed_fraction, 0.0, on_step)
        sim_time = self.move_joints(configs.strike, s.approach_speed_fraction, sim_time, on_step)
        notify('STRIKING')
        contacts = self.contacts()
        sim_time = self._strike(action, sim_time, contacts, on_step, stop_at_object_contact=False)
        notify('RETRACTING')
        sim_time = self.move_joints(configs.lift, s.approach_speed_fraction, sim_time, on_step)
        sim_time = self.move_joints(STOW_CONFIGURATION, s.transfer_speed_fraction, sim_time,
                                    on_step)
        # The real object keeps sliding whatever it touched: follow it until it rests.
        sim_time, off_table, tipped = self.slide(sim_time, contacts, on_step,
                                                 stop_at_object_contact=False)
        return PokeOutcome(final_pose=world.object_pose(), sim_time=sim_time, off_table=off_table,
                           tipped=tipped, arm_collision=contacts.arm_collision,
                           object_collision=contacts.object_collision,
                           joint_speed_ratio=configs.joint_speed_ratio)

    # --- phases ----------------------------------------------------------------------------
    def contacts(self) -> Contacts:
        """A fresh record of what the arm and the object touch from now on."""
        return Contacts(self.world, self._arm_obstacles, self._object_obstacles)

    def _strike(self, action: PokeAction, sim_time: float, contacts: Contacts,
                on_step: StepHook | None, stop_at_object_contact: bool = True) -> float:
        """Joint-velocity strike to just past the contact point, from `sim_time`; the sim time
        at its end. An arm collision always stops it; an object touching an obstacle stops a
        rollout (the poke is rejected anyway)."""
        world, arm = self.world, self.world.arm
        direction = np.array([*action.direction, 0.0])
        contact = np.array([*action.contact_point, action.height])
        velocity = action.speed * direction
        end, steps = sim_time + self.settings.max_strike_time, 0
        while sim_time < end:
            position, _ = arm.ee_pose()
            if float(np.dot(position - contact, direction)) > self.settings.follow_through:
                break
            if steps % self.settings.jacobian_update_steps == 0:
                qd = arm.joint_velocities_for(arm.configuration(), velocity)
                arm.command_velocities(np.clip(qd, -arm.velocity_limits, arm.velocity_limits))
            world.step()
            steps += 1
            sim_time += world.time_step
            if on_step is not None:
                on_step(sim_time)
            contacts.update()
            if contacts.arm_collision or (stop_at_object_contact and contacts.object_collision):
                break
        arm.command_velocities(np.zeros(len(ARM_JOINTS)))
        return sim_time

    def slide(self, sim_time: float, contacts: Contacts, on_step: StepHook | None,
              stop_at_object_contact: bool = True) -> tuple[float, bool, bool]:
        """Step until the object rests; (sim time, left the table, tipped over)."""
        world, s = self.world, self.settings
        end = sim_time + s.max_slide_time
        while sim_time < end:
            world.step()
            sim_time += world.time_step
            if on_step is not None:
                on_step(sim_time)
            off_table, tipped = self.object_lost()
            if off_table or tipped:
                return sim_time, off_table, tipped
            contacts.update(arm=False)
            if contacts.object_collision and stop_at_object_contact:
                break
            linear, yaw_rate = world.object_speed()
            if linear < s.rest_linear_speed and yaw_rate < s.rest_yaw_rate:
                break
        return sim_time, False, False

    def object_lost(self) -> tuple[bool, bool]:
        """(the object has left the table, it has tipped over), now."""
        pose = self.world.object_pose()
        if not self.world.scenario.table.contains(pose.x, pose.y):
            return True, False
        return False, self.world.object_tilt() > self.settings.max_tilt

    def _execution_configurations(
            self, action: PokeAction) -> StrikeConfigurations | Infeasibility:
        """The strike's configurations, for a strike whose replay does not touch an obstacle
        (`_strike_touches`)."""
        configs = self.strike_configurations(action)
        if isinstance(configs, Infeasibility):
            return configs
        if self._strike_touches(action, configs.strike):
            return Infeasibility(InfeasibleKind.STRIKE_PATH_COLLISION,
                                 'the arm would touch an obstacle or the table on the way '
                                 'through the strike')
        return configs

    def _strike_touches(self, action: PokeAction, q_strike: np.ndarray) -> bool:
        """Whether the strike, replayed in this world as a rollout makes it (from the striking
        configuration, under joint-velocity control, the object where it rests), makes the arm
        touch the table or an obstacle. The world's state is restored afterwards.

        The two-point check (striking and contact configurations) is not enough for a poke
        the executor re-anchored 1-3 cm off its plan near an obstacle: such pokes swept the arm
        into S3's and S5's obstacles. Refused instead, they are replanned, and the planner's
        rollout from the new pose makes the very same check, so the two always agree."""
        world = self.world
        state = pb.saveState(physicsClientId=world.client)
        try:
            world.arm.set_configuration(q_strike)
            contacts = self.contacts()
            self._strike(action, 0.0, contacts, None, stop_at_object_contact=False)
            return contacts.arm_collision
        finally:
            pb.restoreState(stateId=state, physicsClientId=world.client)
            pb.removeState(state, physicsClientId=world.client)

    def move_joints(self, target: np.ndarray, speed_fraction: float, sim_time: float,
                    on_step: StepHook | None, via: Sequence[np.ndarray] = (),
                    contacts: Contacts | None = None) -> float:
        """Joint-space straight line to `target` under position control, its slowest joint at
        `speed_fraction` of its velocity limit; through the configurations `via` first, a
        straight line to each, without stopping (a path the hand must follow closely); what
        the arm touches goes into `contacts`, if given (a push's descent and retreat)."""
        world, arm = self.world, self.world.arm
        points = [arm.configuration(), *via, target]
        speeds = speed_fraction * arm.velocity_limits
        durations = [max(float(np.max(np.abs(b - a) / speeds)), world.time_step)
                     for a, b in zip(points, points[1:])]
        ends = np.cumsum(durations)
        elapsed = 0.0
        while elapsed < ends[-1] + self.settings.settle_time:
            leg = min(int(np.searchsorted(ends, elapsed, side='right')), len(durations) - 1)
            fraction = min(1.0, (elapsed - (ends[leg] - durations[leg])) / durations[leg])
            arm.command_positions(points[leg] + fraction * (points[leg + 1] - points[leg]))
            world.step()
            elapsed += world.time_step
            if on_step is not None:
                on_step(sim_time + elapsed)
            if contacts is not None:
                contacts.update()
        return sim_time + elapsed

    def arm_in_collision(self, q: np.ndarray, ignore_object: bool = False) -> bool:
        """Whether the arm, teleported to `q`, touches the table, an obstacle or (unless
        `ignore_object`) the object."""
        return self.arm_touches(q, ignore_object) is not None

    def arm_touches(self, q: np.ndarray, ignore_object: bool = False) -> str | None:
        """What the arm, teleported to `q`, touches, for a refusal's reason: 'the object'
        (unless `ignore_object`), 'an obstacle' or 'the table', in that order; None if
        nothing."""
        world = self.world
        world.arm.set_configuration(q)
        pb.performCollisionDetection(physicsClientId=world.client)
        others = self._arm_obstacles if ignore_object else self._arm_obstacles | {world.object}
        touched = world.touched(world.arm.body, others)
        if not touched:
            return None
        if world.object in touched:
            return 'the object'
        return 'the table' if touched == {world.table} else 'an obstacle'
