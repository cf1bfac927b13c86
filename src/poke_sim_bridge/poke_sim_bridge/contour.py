"""Contour geometry of the object's rectangular footprint: contact points and normals.

The contour is parameterised by arc length s in [0, perimeter), starting at the corner
(+x, -y) of the object frame and running counter-clockwise: the +x face first. A poke at a
contour point strikes along the inward normal, from the striking point d_extend outside.
"""

from __future__ import annotations

import math

from poke_interfaces_py.domain import PlanarPose, PokeAction, Vec2


def perimeter(size: tuple[float, ...]) -> float:
    return 2.0 * (size[0] + size[1])


def contour_point(pose: PlanarPose, size: tuple[float, ...], s: float) -> tuple[Vec2, Vec2, float]:
    """World contact point, outward unit normal and distance to the nearest corner at arc length s."""
    hx, hy = size[0] / 2.0, size[1] / 2.0
    # (first corner, tangent, outward normal, length) of the faces +x, +y, -x, -y.
    faces = (((hx, -hy), (0.0, 1.0), (1.0, 0.0), 2 * hy),
             ((hx, hy), (-1.0, 0.0), (0.0, 1.0), 2 * hx),
             ((-hx, hy), (0.0, -1.0), (-1.0, 0.0), 2 * hy),
             ((-hx, -hy), (1.0, 0.0), (0.0, -1.0), 2 * hx))
    s = s % perimeter(size)
    for (cx, cy), (tx, ty), normal, length in faces:
        if s <= length:
            break
        s -= length
    local = (cx + tx * s, cy + ty * s)
    return _to_world(pose, local), _rotate(normal, pose.yaw), min(s, length - s)


def face_poke(pose: PlanarPose, size: tuple[float, ...], face: int, speed: float,
              d_extend: float, height: float, offset: float = 0.0) -> PokeAction:
    """A poke on face `face` (0: +x, 1: +y, 2: -x, 3: -y in object frame), `offset` along it.

    Convenience for tests and benchmarks: `offset` = 0 strikes the face's centre, through
    the object's centre of mass.
    """
    hx, hy = size[0] / 2.0, size[1] / 2.0
    normal = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[face]
    tangent = (-normal[1], normal[0])
    local = (normal[0] * hx + tangent[0] * offset, normal[1] * hy + tangent[1] * offset)
    return make_poke(_to_world(pose, local), _rotate(normal, pose.yaw), speed, d_extend, height)


def make_poke(contact: Vec2, normal: Vec2, speed: float, d_extend: float,
              height: float) -> PokeAction:
    """The poke at `contact` with outward `normal`, starting d_extend outside the contour."""
    striking = (contact[0] + d_extend * normal[0], contact[1] + d_extend * normal[1])
    return PokeAction(contact_point=contact, normal=normal, striking_point=striking,
                      speed=speed, height=height)


def _rotate(v: Vec2, yaw: float) -> Vec2:
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def _to_world(pose: PlanarPose, local: Vec2) -> Vec2:
    dx, dy = _rotate(local, pose.yaw)
    return (pose.x + dx, pose.y + dy)


def reanchor(action: PokeAction, planned: PlanarPose, observed: PlanarPose) -> PokeAction:
    """The same poke, relative to the object, when the object rests at `observed` instead of
    `planned`: contact point, normal and striking point move rigidly with the object."""
    def carry(point: Vec2) -> Vec2:
        local = _rotate((point[0] - planned.x, point[1] - planned.y), -planned.yaw)
        return _to_world(observed, local)

    return PokeAction(contact_point=carry(action.contact_point),
                      normal=_rotate(action.normal, observed.yaw - planned.yaw),
                      striking_point=carry(action.striking_point),
                      speed=action.speed, height=action.height)
