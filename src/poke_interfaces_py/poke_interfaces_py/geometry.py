"""The object's planar geometry in one place: footprints, overlap, contour, pokes, SE(2).

- Footprints: `rectangle_corners` of an oriented rectangle, `convex_polygons_overlap` (the
  separating-axis test) for footprints against obstacles.
- The contour of the object's rectangular footprint, parameterised by arc length s in
  [0, perimeter), starting at the corner (+x, -y) of the object frame and running
  counter-clockwise (the +x face first), or by face and offset from the face's centre
  (`face_at`, `struck_face`): contact points, outward normals, and the poke at a contour
  point, which strikes along the inward normal from the striking point d_extend outside
  (`make_poke`), or the push there (`make_push`); `reanchor` moves a poke or a push, and
  `carry_pose` a pose, rigidly with the object, and `regrasp` a pick-and-place's grasp.
- The configuration space C = (x, y, yaw): the weighted SE(2) `distance`.

Pure Python and numpy: the planners, the execution logic and the simulator share it.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from poke_interfaces_py.domain import (
    PickPlaceAction, PlanarPose, PokeAction, PushAction, Vec2, wrap_angle,
)


def rectangle_corners(center: Vec2, size_xy: tuple[float, float], yaw: float) -> list[Vec2]:
    """Corners of a rectangle of full size `size_xy` rotated by `yaw` about `center`, CCW."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size_xy[0] / 2.0, size_xy[1] / 2.0
    return [(center[0] + c * dx - s * dy, center[1] + s * dx + c * dy)
            for dx, dy in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]


def convex_polygons_overlap(a: Sequence[Vec2], b: Sequence[Vec2], eps: float = 1e-9) -> bool:
    """True if two convex polygons share interior area (touching edges do not count).

    Separating-axis test: the polygons are disjoint iff their projections onto some edge
    normal of either polygon do not overlap. Exact for footprints (oriented rectangles).
    """
    for poly in (a, b):
        for i, (x0, y0) in enumerate(poly):
            x1, y1 = poly[(i + 1) % len(poly)]
            nx, ny = y0 - y1, x1 - x0
            pa = [nx * x + ny * y for x, y in a]
            pb = [nx * x + ny * y for x, y in b]
            if max(pa) <= min(pb) + eps or max(pb) <= min(pa) + eps:
                return False
    return True


def perimeter(size: tuple[float, ...]) -> float:
    return 2.0 * (size[0] + size[1])


FACE_NORMALS: tuple[Vec2, ...] = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))
"""Outward normals of the faces 0: +x, 1: +y, 2: -x, 3: -y in the object frame; a face's
tangent is its normal turned a quarter turn counter-clockwise."""


def face_length(size: tuple[float, ...], face: int) -> float:
    return size[1] if face % 2 == 0 else size[0]


def face_at(size: tuple[float, ...], s: float) -> tuple[int, float]:
    """The face at arc length s and the offset from its centre along its tangent."""
    s = s % perimeter(size)
    for face in range(3):
        length = face_length(size, face)
        if s <= length:
            return face, s - length / 2.0
        s -= length
    return 3, s - face_length(size, 3) / 2.0


def contour_point(pose: PlanarPose, size: tuple[float, ...], s: float) -> tuple[Vec2, Vec2, float]:
    """World contact point, outward unit normal and distance to the nearest corner at arc length s."""
    face, offset = face_at(size, s)
    half = face_length(size, face) / 2.0
    return _face_point(pose, size, face, offset) + (half - abs(offset),)


def struck_face(pose: PlanarPose, size: tuple[float, ...], action: PokeAction) -> tuple[int, float]:
    """The face of the object at `pose` that `action` strikes, and the contact point's offset
    from the face's centre along its tangent."""
    normal = _rotate(action.normal, -pose.yaw)
    face = max(range(4), key=lambda f: FACE_NORMALS[f][0] * normal[0] + FACE_NORMALS[f][1] * normal[1])
    local = _rotate((action.contact_point[0] - pose.x, action.contact_point[1] - pose.y), -pose.yaw)
    nx, ny = FACE_NORMALS[face]
    return face, -ny * local[0] + nx * local[1]


def _face_point(pose: PlanarPose, size: tuple[float, ...], face: int,
                offset: float) -> tuple[Vec2, Vec2]:
    """World point `offset` along face `face` from its centre, and the face's outward normal."""
    hx, hy = size[0] / 2.0, size[1] / 2.0
    nx, ny = FACE_NORMALS[face]
    local = (nx * hx - ny * offset, ny * hy + nx * offset)
    return _to_world(pose, local), _rotate((nx, ny), pose.yaw)


def face_poke(pose: PlanarPose, size: tuple[float, ...], face: int, speed: float,
              d_extend: float, height: float, offset: float = 0.0) -> PokeAction:
    """A poke on face `face` (`FACE_NORMALS`), `offset` along its tangent from its centre:
    `offset` = 0 strikes through the object's centre of mass."""
    point, normal = _face_point(pose, size, face, offset)
    return make_poke(point, normal, speed, d_extend, height)


def make_poke(contact: Vec2, normal: Vec2, speed: float, d_extend: float,
              height: float) -> PokeAction:
    """The poke at `contact` with outward `normal`, starting d_extend outside the contour."""
    striking = (contact[0] + d_extend * normal[0], contact[1] + d_extend * normal[1])
    return PokeAction(contact_point=contact, normal=normal, striking_point=striking,
                      speed=speed, height=height)


def make_push(contact: Vec2, normal: Vec2, standoff: float, distance: float, speed: float,
              height: float) -> PushAction:
    """The push at `contact` with outward `normal`: along the inward normal, from `standoff`
    outside the contour to `distance` past the contact point."""
    approach = (contact[0] + standoff * normal[0], contact[1] + standoff * normal[1])
    return PushAction(contact_point=contact, direction=(-normal[0], -normal[1]),
                      approach_point=approach, distance=distance, speed=speed, height=height)


def _rotate(v: Vec2, yaw: float) -> Vec2:
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def _to_world(pose: PlanarPose, local: Vec2) -> Vec2:
    dx, dy = _rotate(local, pose.yaw)
    return (pose.x + dx, pose.y + dy)


def carry_point(point: Vec2, planned: PlanarPose, observed: PlanarPose) -> Vec2:
    """`point`, given relative to an object planned to rest at `planned`, moved rigidly with
    the object to `observed`."""
    local = _rotate((point[0] - planned.x, point[1] - planned.y), -planned.yaw)
    return _to_world(observed, local)


def carry_pose(pose: PlanarPose, planned: PlanarPose, observed: PlanarPose) -> PlanarPose:
    """`pose`, given relative to `planned`, moved rigidly with the object to `observed`."""
    x, y = carry_point((pose.x, pose.y), planned, observed)
    return PlanarPose(x, y, pose.yaw + observed.yaw - planned.yaw)


def reanchor(action: PokeAction | PushAction, planned: PlanarPose,
             observed: PlanarPose) -> PokeAction | PushAction:
    """The same poke or push, relative to the object, when the object rests at `observed`
    instead of `planned`: contact point, normal (push direction) and striking (approach)
    point move rigidly with the object."""
    if isinstance(action, PushAction):
        return dataclasses.replace(
            action, contact_point=carry_point(action.contact_point, planned, observed),
            direction=_rotate(action.direction, observed.yaw - planned.yaw),
            approach_point=carry_point(action.approach_point, planned, observed))
    return PokeAction(contact_point=carry_point(action.contact_point, planned, observed),
                      normal=_rotate(action.normal, observed.yaw - planned.yaw),
                      striking_point=carry_point(action.striking_point, planned, observed),
                      speed=action.speed, height=action.height)


def regrasp(action: PickPlaceAction, observed: PlanarPose) -> PickPlaceAction:
    """The same pick-and-place of an object that rests at `observed` instead of its planned
    grasp pose: the grasp moves and turns with the object, so the fingers close across the
    same side; the place pose stays as planned, and with it the hand's yaw there
    (`place_hand_yaw`: the place's reach does not change)."""
    turn = observed.yaw - action.grasp_pose.yaw
    return PickPlaceAction(grasp_pose=observed, grasp_yaw=wrap_angle(action.grasp_yaw + turn),
                           place_pose=action.place_pose, lift_height=action.lift_height)


def distance(a: PlanarPose, b: PlanarPose, yaw_weight: float) -> float:
    """Weighted SE(2) distance: sqrt(dx^2 + dy^2 + (w * dyaw)^2), w in metres per radian."""
    dyaw = wrap_angle(a.yaw - b.yaw)
    return math.sqrt((a.x - b.x) ** 2 + (a.y - b.y) ** 2 + (yaw_weight * dyaw) ** 2)


def distances_to(xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, target: PlanarPose,
                 yaw_weight: float, yaw_period: float = 2.0 * math.pi) -> np.ndarray:
    """Vectorised `distance` from many poses to `target` (for nearest-neighbour queries). With
    `yaw_period` pi, yaws half a turn apart count as the same (a box looks, and is struck,
    the same when turned by pi)."""
    dyaw = (yaws - target.yaw + yaw_period / 2.0) % yaw_period - yaw_period / 2.0
    return np.sqrt((xs - target.x) ** 2 + (ys - target.y) ** 2 + (yaw_weight * dyaw) ** 2)
