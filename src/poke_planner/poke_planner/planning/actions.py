"""Candidate pokes from a node towards q_rand (SPEC §6 steps 2-4).

Contour points are sampled uniformly by arc length; a point is kept when it lies inside the
cone with its apex at the object's centre that opens away from q_rand (the far side of the
object, so the strike drives the object towards q_rand), is at least `corner_margin` from a
corner, and its outward normal faces away from q_rand. Its striking point is d_extend
outside the contour.

Speeds: joint speeds grow linearly with the end-effector speed, so the simulator tells the
fastest feasible speed v_max of each point at once; `speeds_per_point` speeds are drawn in
[speed_min, min(speed_max, v_max)] (the same distribution as rejection sampling in
[speed_min, speed_max], without wasted samples), and the first one is the fastest with a
`speed_margin` below v_max: the longest poke available there that still executes when the
object rests a little off the planned pose (the executor re-anchors pokes to it).
"""
from __future__ import annotations

import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose, Vec2
from poke_interfaces_py.geometry import contour_point, perimeter
from poke_planner.planning.settings import PlannerSettings


def in_cone(point: tuple[float, float], apex: tuple[float, float], axis: tuple[float, float],
            half_angle: float) -> bool:
    """True if `point` lies within `half_angle` of the unit `axis` seen from `apex`."""
    dx, dy = point[0] - apex[0], point[1] - apex[1]
    norm = math.hypot(dx, dy)
    if norm == 0.0:
        return False
    return (dx * axis[0] + dy * axis[1]) / norm >= math.cos(half_angle)


def candidate_contacts(pose: PlanarPose, target: PlanarPose, size: tuple[float, ...],
                       settings: PlannerSettings, rng: np.random.Generator) -> list[tuple[Vec2, Vec2]]:
    """(contact point, outward normal) pairs on the far side of the object at `pose` from `target`."""
    away = (pose.x - target.x, pose.y - target.y)
    norm = math.hypot(*away)
    if norm < 1e-9:
        return []
    axis = (away[0] / norm, away[1] / norm)
    contacts = []
    for s in rng.uniform(0.0, perimeter(size), settings.contour_samples):
        point, normal, corner_distance = contour_point(pose, size, float(s))
        if (corner_distance >= settings.corner_margin
                and normal[0] * axis[0] + normal[1] * axis[1] > 0.0
                and in_cone(point, pose.position(), axis, settings.cone_half_angle)):
            contacts.append((point, normal))
    return contacts


def sample_speeds(max_speed: float, settings: PlannerSettings, rng: np.random.Generator) -> list[float]:
    """Speeds for one contact point whose fastest feasible speed is `max_speed` (may be none)."""
    top = min(settings.speed_max, (1.0 - settings.speed_margin) * max_speed)
    if top < settings.speed_min:
        return []
    return [top, *(float(v) for v in rng.uniform(settings.speed_min, top,
                                                  settings.speeds_per_point - 1))]
