"""The PyBullet world of a scenario: table, static obstacles, the object, the Panda arms.

The world's state between pokes is fully described by the object's resting planar pose: the
arm is placed at the striking configuration for every poke, and `place_object` re-creates
the object body so that no contact cache or solver state survives from earlier pokes. This
makes a poke a pure function of (pose, action), together with deterministic broadphase pair
ordering — a planner can "restore" any graph node and a fresh world re-simulates a plan
exactly (checked in the tests).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import pybullet as pb

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import Box, Scenario
from poke_sim_bridge.panda import PandaArm

TIME_STEP = 1.0 / 240.0
# Object placements after which the world is rebuilt in a fresh simulation (`_rebuild`):
# 2,000 cost one rebuild (about 70 ms) per 5-10 s of rollouts.
REBUILD_AFTER_PLACEMENTS = 2000
RESTING_CONTACT_DISTANCE = 1e-4  # m: closer than this counts as resting against a body


@dataclass(frozen=True)
class WorldSnapshot:
    """A saved world state: the object at rest at `pose`."""

    pose: PlanarPose


class PokeWorld:
    """A scenario's PyBullet world on its own client (DIRECT by default, GUI on request).

    `robots='poking'` loads only robot 1 (what planning rollouts need); `'all'` loads every
    robot of the scenario (the sim bridge, reachability of robot 2, pictures).
    """

    def __init__(self, scenario: Scenario, gui: bool = False, robots: str = 'poking',
                 time_step: float = TIME_STEP) -> None:
        if robots not in ('poking', 'all'):
            raise ValueError(f"robots must be 'poking' or 'all', got {robots!r}")
        self.scenario = scenario
        self.time_step = time_step
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        self._robots = scenario.robots if robots == 'all' else scenario.robots[:1]
        self._build()
        self.object: int | None = None
        self._fresh_at: PlanarPose | None = None
        self._placements = 0
        self.place_object(scenario.object.start)

    @property
    def arm(self) -> PandaArm:
        """Robot 1's arm, the one that pokes."""
        return self.arms[0]

    def close(self) -> None:
        if self.client >= 0:
            pb.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> PokeWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- object state ----------------------------------------------------------------------
    def place_object(self, pose: PlanarPose) -> None:
        """Put the object at rest at `pose` as a brand-new body (no state carried over).

        Creating a body costs about 1 ms, so a body placed at `pose` and not stepped since is
        kept: it is in exactly the state a new one would be.
        """
        if self._fresh_at == pose:
            return
        self._placements += 1
        if self._placements > REBUILD_AFTER_PLACEMENTS:
            self._rebuild()
        if self.object is not None:
            pb.removeBody(self.object, physicsClientId=self.client)
        spec = self.scenario.object
        self.object = pb.createMultiBody(
            spec.mass, self._object_shape, self._object_visual,
            basePosition=[pose.x, pose.y, spec.half_height],
            baseOrientation=pb.getQuaternionFromEuler([0.0, 0.0, pose.yaw]),
            physicsClientId=self.client)
        pb.changeDynamics(self.object, -1, lateralFriction=spec.friction,
                          physicsClientId=self.client)
        self._fresh_at = pose

    def set_object_dynamics(self, friction: float, mass: float) -> None:
        """Give the object this friction and mass, at once and in every later placement."""
        spec = self.scenario.object
        if (spec.friction, spec.mass) != (friction, mass):
            self.scenario = self.scenario.with_object_dynamics(friction, mass)
            pb.changeDynamics(self.object, -1, mass=mass, lateralFriction=friction,
                              physicsClientId=self.client)
            self._fresh_at = None  # a placement makes a new body of it: no history at all

    def object_pose(self) -> PlanarPose:
        position, orientation = pb.getBasePositionAndOrientation(self.object,
                                                                 physicsClientId=self.client)
        yaw = pb.getEulerFromQuaternion(orientation)[2]
        return PlanarPose(position[0], position[1], yaw)

    def object_height(self) -> float:
        return pb.getBasePositionAndOrientation(self.object, physicsClientId=self.client)[0][2]

    def object_tilt(self) -> float:
        """Angle (rad) between the object's up axis and world z: > 0 means it is tipping."""
        orientation = pb.getBasePositionAndOrientation(self.object,
                                                       physicsClientId=self.client)[1]
        up_z = pb.getMatrixFromQuaternion(orientation)[8]
        return math.acos(max(-1.0, min(1.0, up_z)))

    def object_speed(self) -> tuple[float, float]:
        """(planar linear speed m/s, |yaw rate| rad/s) of the object."""
        linear, angular = pb.getBaseVelocity(self.object, physicsClientId=self.client)
        return math.hypot(linear[0], linear[1]), abs(angular[2])

    def snapshot(self) -> WorldSnapshot:
        return WorldSnapshot(self.object_pose())

    def restore(self, snapshot: WorldSnapshot) -> None:
        self.place_object(snapshot.pose)

    # --- contacts --------------------------------------------------------------------------
    def touching(self, body: int, others: frozenset[int]) -> bool:
        """True if `body` has a contact point with any body in `others` after the last step."""
        return any(contact[2] in others
                   for contact in pb.getContactPoints(body, physicsClientId=self.client))

    def touched(self, body: int, others: frozenset[int]) -> frozenset[int]:
        """The bodies of `others` that `body` has a contact point with after the last step."""
        return frozenset(contact[2] for contact in
                         pb.getContactPoints(body, physicsClientId=self.client)
                         if contact[2] in others)

    def within(self, body: int, others: frozenset[int], distance: float) -> frozenset[int]:
        """The bodies of `others` closer than `distance` (m) to `body` now, without stepping (a
        geometric query: it leaves the simulation's state alone). A step gives contact points
        only with bodies touched or overlapped (at a gap of 1 mm, none): within
        RESTING_CONTACT_DISTANCE is the same test before any step."""
        return frozenset(other for other in others if pb.getClosestPoints(
            body, other, distance, physicsClientId=self.client))

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self.client)
        self._fresh_at = None

    # --- construction ----------------------------------------------------------------------
    def _build(self) -> None:
        """Everything but the object, in an empty simulation."""
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=self.client)
        pb.setTimeStep(self.time_step, physicsClientId=self.client)
        # Without this, the broadphase's pair order depends on earlier motions (IK probes,
        # earlier pokes near obstacles) and a poke's outcome drifts with the world's history.
        pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=self.client)
        self.table = self._add_table()
        self.obstacles = [self._add_static_box(box) for box in self.scenario.static_boxes()]
        self.arms = [PandaArm(self.client, robot.base) for robot in self._robots]
        half = [s / 2.0 for s in self.scenario.object.size]
        self._object_shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half,
                                                     physicsClientId=self.client)
        self._object_visual = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=half, rgbaColor=[0.2, 0.4, 0.9, 1.0],
            physicsClientId=self.client)

    def _rebuild(self) -> None:
        """The same world in a fresh simulation, the arms where they were: PyBullet keeps
        about 0.85 KB for every body removed after a step (measured: +8.5 MB over 10,000
        placements), so a planner's world grew by tens of MB over a thousand requests. The
        body ids come out the same, so references to the old ones stay valid."""
        configurations = [arm.configuration() for arm in self.arms]
        ids = (self.table, self.obstacles, [arm.body for arm in self.arms])
        pb.resetSimulation(physicsClientId=self.client)
        self._build()
        if (self.table, self.obstacles, [arm.body for arm in self.arms]) != ids:
            raise RuntimeError('rebuilding the world gave its bodies other ids')
        for arm, q in zip(self.arms, configurations):
            arm.set_configuration(q)
        self.object = None
        self._placements = 0

    def _add_table(self) -> int:
        table = self.scenario.table
        half = [(table.x_max - table.x_min) / 2.0, (table.y_max - table.y_min) / 2.0,
                table.thickness / 2.0]
        center = [(table.x_max + table.x_min) / 2.0, (table.y_max + table.y_min) / 2.0,
                  -table.thickness / 2.0]
        body = self._static_body(half, center, 0.0, [0.75, 0.6, 0.45, 1.0])
        pb.changeDynamics(body, -1, lateralFriction=table.friction, physicsClientId=self.client)
        return body

    def _add_static_box(self, box: Box) -> int:
        half = [s / 2.0 for s in box.size]
        center = [box.center[0], box.center[1], box.base_z + box.size[2] / 2.0]
        return self._static_body(half, center, box.yaw, [0.85, 0.2, 0.2, 1.0])

    def _static_body(self, half: list[float], center: list[float], yaw: float,
                     rgba: list[float]) -> int:
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=rgba,
                                      physicsClientId=self.client)
        return pb.createMultiBody(0.0, shape, visual, basePosition=center,
                                  baseOrientation=pb.getQuaternionFromEuler([0.0, 0.0, yaw]),
                                  physicsClientId=self.client)
