"""Candidate pokes from a node towards q_rand (SPEC §6 steps 2-4).

Contour points are sampled uniformly by arc length; a point is kept when it lies inside the
cone with its apex at the object's centre that opens away from q_rand (the far side of the
object, so the strike drives the object towards q_rand), is at least `corner_margin` from a
corner (`contact_at`), and its outward normal faces away from q_rand. Its striking point is
d_extend outside the contour; strikes whose hand would hit an obstacle are dropped before the
simulator is asked for their fastest feasible speed (`feasible_strikes`).

Speeds: joint speeds grow linearly with the end-effector speed, so the simulator tells the
fastest feasible speed v_max of each point at once; `speeds_per_point` speeds are drawn in
[speed_min, min(speed_max, v_max)] (the same distribution as rejection sampling in
[speed_min, speed_max], without wasted samples), and the first one is the fastest with a
`speed_margin` below v_max: the longest poke available there that still executes when the
object rests a little off the planned pose (the executor re-anchors pokes to it).
`speed_range` is that interval, for planners that choose the speed themselves (OMPL's).
"""
from __future__ import annotations

import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction, Vec2
from poke_interfaces_py.geometry import contour_point, make_poke, perimeter
from poke_interfaces_py.outcome import Infeasibility
from poke_planner.planning.models.hand_clearance import HandClearance
from poke_planner.planning.rollouts import Rollouts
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
        contact = contact_at(pose, size, float(s), settings.corner_margin)
        if contact is None:
            continue
        point, normal = contact
        if (normal[0] * axis[0] + normal[1] * axis[1] > 0.0
                and in_cone(point, pose.position(), axis, settings.cone_half_angle)):
            contacts.append(contact)
    return contacts


def contact_at(pose: PlanarPose, size: tuple[float, ...], s: float,
               corner_margin: float) -> tuple[Vec2, Vec2] | None:
    """(contact point, outward normal) at arc length `s` along the contour of the object at
    `pose`, or None within `corner_margin` of a corner (where the normal is ill-defined)."""
    point, normal, corner_distance = contour_point(pose, size, s)
    return (point, normal) if corner_distance >= corner_margin else None


def feasible_strikes(pose: PlanarPose, contacts: list[tuple[Vec2, Vec2]], height: float,
                     d_extend: float, hand_clearance: HandClearance,
                     rollouts: Rollouts) -> list[tuple[PokeAction, float]]:
    """(strike at speed 1, its fastest feasible speed) for each of `contacts` on the object at
    `pose` that the arm can make: strikes whose hand would hit an obstacle are dropped before
    the simulator's IK is paid for (one vectorised test for the batch), then those the
    simulator finds infeasible."""
    probes = [make_poke(point, normal, 1.0, d_extend, height) for point, normal in contacts]
    if probes:
        blocked = hand_clearance.blocked([probe.striking_point[0] for probe in probes],
                                         [probe.striking_point[1] for probe in probes],
                                         [probe.direction_yaw for probe in probes])
        probes = [probe for probe, hit in zip(probes, blocked) if not hit]
    limits = rollouts.max_speeds([(pose, probe) for probe in probes])
    return [(probe, limit) for probe, limit in zip(probes, limits)
            if not isinstance(limit, Infeasibility)]


def speed_range(max_speed: float, settings: PlannerSettings) -> tuple[float, float] | None:
    """(slowest, fastest) speed planned at a contact point whose fastest feasible speed is
    `max_speed`: the fastest keeps `speed_margin` below it; None if that is below speed_min."""
    top = min(settings.speed_max, (1.0 - settings.speed_margin) * max_speed)
    return None if top < settings.speed_min else (settings.speed_min, top)


def sample_speeds(max_speed: float, settings: PlannerSettings, rng: np.random.Generator) -> list[float]:
    """Speeds for one contact point whose fastest feasible speed is `max_speed` (may be none)."""
    speeds = speed_range(max_speed, settings)
    if speeds is None:
        return []
    low, top = speeds
    return [top, *(float(v) for v in rng.uniform(low, top, settings.speeds_per_point - 1))]
