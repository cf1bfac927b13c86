"""Scenario domain types: table, robots, object, goal region, obstacles, divider with tunnel.

All lengths in metres, angles in radians, frame `world` (origin at robot 1's base on the table
plane, x across the table towards robot 2, z up). The table top is the plane z = 0.
`poke_interfaces_py.scenario_loader` builds these from `config/<name>.yaml`.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

from poke_interfaces_py.domain import PlanarPose, Vec2
from poke_interfaces_py.geometry import convex_polygons_overlap, rectangle_corners


@dataclass(frozen=True)
class Box:
    """A static box: footprint centre (x, y), full size (sx, sy, sz), yaw; bottom at `base_z`."""

    center: Vec2
    size: tuple[float, float, float]
    yaw: float = 0.0
    base_z: float = 0.0

    def corners(self) -> list[Vec2]:
        """Footprint corners, counter-clockwise."""
        return rectangle_corners(self.center, (self.size[0], self.size[1]), self.yaw)

    def contains(self, x: float, y: float) -> bool:
        """True if (x, y) lies inside the footprint (boundary included)."""
        dx, dy = x - self.center[0], y - self.center[1]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (abs(c * dx + s * dy) <= self.size[0] / 2.0
                and abs(-s * dx + c * dy) <= self.size[1] / 2.0)

    def blocks(self, footprint: Sequence[Vec2], height: float) -> bool:
        """True if a prism with `footprint`, standing on the table and `height` tall, hits it.

        The box is hit when the footprints share area and the z ranges [0, height] and
        [base_z, base_z + sz] overlap, so an object lower than a tunnel passes under a lintel.
        """
        return (self.base_z < height and self.base_z + self.size[2] > 0.0
                and convex_polygons_overlap(self.corners(), footprint))


@dataclass(frozen=True)
class Table:
    """The table top: an axis-aligned rectangle at z = 0 with its lateral friction."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    friction: float = 1.0
    thickness: float = 0.05

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True if (x, y) is on the table at least `margin` inside its edges."""
        return (self.x_min + margin <= x <= self.x_max - margin
                and self.y_min + margin <= y <= self.y_max - margin)


@dataclass(frozen=True)
class Robot:
    """A Panda arm mounted on the table plane at `base` = (x, y, yaw)."""

    name: str
    base: tuple[float, float, float]


@dataclass(frozen=True)
class ObjectSpec:
    """The manipulated cuboid: full size (sx, sy, sz), mass (kg), friction, start pose."""

    size: tuple[float, float, float]
    mass: float
    friction: float
    start: PlanarPose

    @property
    def half_height(self) -> float:
        return self.size[2] / 2.0

    def footprint(self, pose: PlanarPose | None = None) -> list[Vec2]:
        """Footprint corners (CCW) of the object at `pose` (default: its start pose)."""
        pose = self.start if pose is None else pose
        return rectangle_corners((pose.x, pose.y), (self.size[0], self.size[1]), pose.yaw)


@dataclass(frozen=True)
class GoalRegion:
    """A disc of radius `tolerance` around `position` on the table (yaw is free)."""

    position: Vec2
    tolerance: float

    def contains(self, pose: PlanarPose, tolerance: float | None = None) -> bool:
        radius = self.tolerance if tolerance is None else tolerance
        return math.hypot(pose.x - self.position[0], pose.y - self.position[1]) <= radius


@dataclass(frozen=True)
class Divider:
    """A straight wall across the table with a tunnel opening at table level.

    The wall runs along axis `along` ('x' or 'y') at coordinate `at` on the other axis and
    spans the whole table. The tunnel is `tunnel_width` wide around `tunnel_center` (a
    coordinate along the wall) and `tunnel_height` high; the wall continues above it (a
    lintel), so an object lower than the tunnel can slide through but the hand cannot.
    """

    along: str
    at: float
    thickness: float
    height: float
    tunnel_center: float
    tunnel_width: float
    tunnel_height: float

    def span(self, table: Table) -> tuple[float, float]:
        """The wall's extent along its own axis: the table's extent."""
        return (table.x_min, table.x_max) if self.along == 'x' else (table.y_min, table.y_max)

    def boxes(self, table: Table) -> list[Box]:
        """The wall as static boxes: the side segments (on the table) and the lintel.

        The lintel is the last box; it is the only one with `base_z` > 0 (= tunnel height).
        """
        lo = self.tunnel_center - self.tunnel_width / 2.0
        hi = self.tunnel_center + self.tunnel_width / 2.0
        start, end = self.span(table)
        pieces = [((a + b) / 2.0, b - a, self.height, 0.0)
                  for a, b in ((start, lo), (hi, end)) if b - a > 1e-6]
        pieces.append((self.tunnel_center, self.tunnel_width, self.height - self.tunnel_height,
                       self.tunnel_height))
        return [self._box(middle, length, height, base_z)
                for middle, length, height, base_z in pieces]

    def _box(self, middle: float, length: float, height: float, base_z: float) -> Box:
        if self.along == 'x':
            return Box((middle, self.at), (length, self.thickness, height), base_z=base_z)
        return Box((self.at, middle), (self.thickness, length, height), base_z=base_z)


@dataclass(frozen=True)
class Scenario:
    """Everything a world, a planner and a picture need to know about one task."""

    name: str
    description: str
    table: Table
    robots: tuple[Robot, ...]
    object: ObjectSpec
    goal: GoalRegion
    obstacles: tuple[Box, ...] = ()
    divider: Divider | None = None
    source: str = ''

    @property
    def poking_robot(self) -> Robot:
        """Robot 1, the one that pokes."""
        return self.robots[0]

    def with_object_dynamics(self, friction: float, mass: float) -> Scenario:
        """The same scenario with the object's friction and mass replaced: the object as
        estimated, or as a disturbed run draws it."""
        return dataclasses.replace(self, object=dataclasses.replace(
            self.object, friction=friction, mass=mass))

    def bare(self) -> Scenario:
        """The same table, robots and object without obstacles or divider (where the poke
        models are built: they describe the object and the arm, not the scene)."""
        return dataclasses.replace(self, obstacles=(), divider=None)

    def static_boxes(self) -> list[Box]:
        """Obstacles and divider parts: everything the arm and object must not touch."""
        boxes = list(self.obstacles)
        if self.divider is not None:
            boxes.extend(self.divider.boxes(self.table))
        return boxes
