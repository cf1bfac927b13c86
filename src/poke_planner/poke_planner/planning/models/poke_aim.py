"""Re-aiming a poke that stopped near the goal, with a local model fitted to the data set.

A poke's slide has a direction and a length. On one face of the box, the direction is set by
where the face is struck (the offset u from its centre: an off-centre strike turns the box and
bends its slide) and the length by the speed (length ∝ v^p, p near 2 for a sliding object).
`aim` takes a simulated poke that stopped near, but not in, the goal, and corrects it by one
Newton step of that model: the offset by the error in slide direction over the local slope
dφ/du, the speed by (wanted / achieved length)^(1/p). Both slopes are least-squares fits to
the data set's pokes on the same face near the same offset; the anchor is the simulated
outcome itself, so what the fit gets wrong is only the step, and aiming again from the
aimed poke's outcome corrects it. The data set's 300 pokes land on ~300 discrete spots
around a node: near robot 1's reach, where the goal lies beyond it (S6), few of them fall in
the goal region, but the spots between them are one aimed poke away.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction, Vec2, wrap_angle
from poke_interfaces_py.geometry import (
    FACE_NORMALS, face_at, face_length, face_poke, struck_face,
)
from poke_planner.planning.models.poke_dataset import PokeDataset

WINDOW = 0.25
"""Pokes within this fraction of the face's length of the offset are fitted."""
MIN_POKES = 6
"""Fewer data-set pokes than this in the window: no fit, no aim."""
MIN_SLOPE = 0.5
"""|dφ/du| below this (rad/m) turns the slide too little to aim by offset: speed only."""


@dataclass(frozen=True)
class _FacePokes:
    """The data set's pokes in face coordinates: offset, log speed, slide direction relative
    to the face's inward normal, log slide length."""

    face: np.ndarray
    offset: np.ndarray
    log_speed: np.ndarray
    direction: np.ndarray
    log_length: np.ndarray


class PokeAim:
    """Aimed pokes for one object (its data set)."""

    def __init__(self, dataset: PokeDataset, d_extend: float, corner_margin: float) -> None:
        self.dataset, self._d_extend, self._corner_margin = dataset, d_extend, corner_margin

    @functools.cached_property
    def _pokes(self) -> _FacePokes:
        rows, size = self.dataset.rows, self.dataset.size
        faces = np.array([face_at(size, float(s)) for s in rows[:, 0]])
        face = faces[:, 0].astype(int)
        normals = np.array(FACE_NORMALS)[face]
        inward = -normals
        tangent = np.column_stack([-normals[:, 1], normals[:, 0]])
        along = rows[:, 2] * inward[:, 0] + rows[:, 3] * inward[:, 1]
        across = rows[:, 2] * tangent[:, 0] + rows[:, 3] * tangent[:, 1]
        length = np.hypot(along, across)
        keep = length > 1e-4
        return _FacePokes(face[keep], faces[keep, 1], np.log(rows[keep, 1]),
                          np.arctan2(across, along)[keep], np.log(length[keep]))

    def aim(self, start: PlanarPose, action: PokeAction, end: PlanarPose,
            target: Vec2) -> PokeAction | None:
        """The poke from `start` on the face `action` struck, corrected so that the slide
        that ended at `end` ends at `target`; None where the data set cannot say how (too
        few pokes near the offset) or the correction is nil. Its speed is not checked
        against the arm's limit."""
        size = self.dataset.size
        face, offset = struck_face(start, size, action)
        slopes = self._slopes(face, offset)
        if slopes is None:
            return None
        turn_rate, power = slopes
        achieved = _in_face_frame(start, face, (end.x - start.x, end.y - start.y))
        wanted = _in_face_frame(start, face, (target[0] - start.x, target[1] - start.y))
        if wanted[0] <= 0.0 or math.hypot(*achieved) < 1e-4:
            return None  # the target lies behind the face: no poke on it gets there
        half = face_length(size, face) / 2.0 - self._corner_margin
        step = WINDOW * 2.0 * half
        new_offset = offset
        if abs(turn_rate) >= MIN_SLOPE:
            turn = wrap_angle(math.atan2(wanted[1], wanted[0]) - math.atan2(achieved[1], achieved[0]))
            new_offset = offset + float(np.clip(turn / turn_rate, -step, step))
            new_offset = float(np.clip(new_offset, -half, half))
        speed = action.speed * (math.hypot(*wanted) / math.hypot(*achieved)) ** (1.0 / power)
        if math.isclose(new_offset, offset, abs_tol=1e-4) and math.isclose(speed, action.speed,
                                                                            rel_tol=1e-3):
            return None
        return face_poke(start, size, face, speed, self._d_extend, action.height, new_offset)

    def _slopes(self, face: int, offset: float) -> tuple[float, float] | None:
        """(dφ/du, p) near `offset` on `face`: slide direction against offset and log length
        against log speed, each fitted with the other regressor held in the fit."""
        pokes = self._pokes
        window = WINDOW * face_length(self.dataset.size, face)
        near = (pokes.face == face) & (np.abs(pokes.offset - offset) <= window)
        if near.sum() < MIN_POKES:
            return None
        design = np.column_stack([np.ones(near.sum()), pokes.offset[near] - offset,
                                  pokes.log_speed[near]])
        turn = np.linalg.lstsq(design, pokes.direction[near], rcond=None)[0][1]
        power = np.linalg.lstsq(design, pokes.log_length[near], rcond=None)[0][2]
        if not power > 0.5:
            return None  # slides that do not grow with speed: nothing to aim with
        return float(turn), float(power)


def _in_face_frame(pose: PlanarPose, face: int, vector: Vec2) -> Vec2:
    """A world vector in the frame (inward normal, tangent) of `face` of the object at `pose`."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    local = (c * vector[0] + s * vector[1], -s * vector[0] + c * vector[1])
    nx, ny = FACE_NORMALS[face]
    return (-nx * local[0] - ny * local[1], -ny * local[0] + nx * local[1])

