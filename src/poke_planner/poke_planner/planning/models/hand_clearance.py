"""Which strikes the hand cannot make because it would hit an obstacle, without IK.

The Panda hand strikes fingertips first with its fingers opening across the strike, so from
above it is a bar about 20 cm wide and a few centimetres deep that sweeps from the striking
point to just past the contact point. A strike whose bar overlaps an obstacle's or a divider
part's footprint collides (the arm comes down from above, so a lintel over a tunnel blocks it
too). Calibrated against the simulator's own check (IK, then collision of the arm at the
striking and contact configurations) on 2,400 strikes near the obstacles of S3, S5 and two
generated scenes, 663 of which collide: a bar of half-width 0.10 m starting 0.02 m behind the
striking point predicted 614 of the 663 collisions and no strike that is free. The map is a
filter for candidates: the simulator still checks every poke it runs.

`HandClearance.blocked` tests the bar exactly (the planners' candidates, a few hundred per
iteration); `StrikeGrid` tabulates it, with the bar shrunk by the grid's own rounding, for the
pokes-to-go map's millions of strikes.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from poke_interfaces_py.scenario import Box

HALF_WIDTH = 0.10  # m across the strike
BEHIND = 0.02  # m behind the striking point
FOLLOW_THROUGH = 0.01  # m past the contact point (PokeSettings.follow_through)


class HandClearance:
    """Whether a strike from a striking point along a direction puts the hand into an obstacle."""

    def __init__(self, boxes: Sequence[Box], d_extend: float, shrink: float = 0.0) -> None:
        self.boxes = tuple(boxes)
        # The bar in the strike frame: from BEHIND behind the striking point to FOLLOW_THROUGH
        # past the contact point (d_extend ahead), HALF_WIDTH either side.
        self._half_length = (BEHIND + d_extend + FOLLOW_THROUGH) / 2.0 - shrink
        self._half_width = HALF_WIDTH - shrink
        self._offset = (d_extend + FOLLOW_THROUGH - BEHIND) / 2.0

    @property
    def reach(self) -> float:
        """Farthest point of the bar from the striking point (m)."""
        return math.hypot(self._half_width, abs(self._offset) + self._half_length)

    def blocked(self, striking_x: np.ndarray | float, striking_y: np.ndarray | float,
                direction_yaw: np.ndarray | float,
                boxes: Sequence[Box] | None = None) -> np.ndarray:
        """True for each strike whose hand bar overlaps an obstacle's footprint (of `boxes`
        if given, else of every obstacle)."""
        x, y, yaw = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in
                                          (striking_x, striking_y, direction_yaw)))
        c, s = np.cos(yaw), np.sin(yaw)
        cx, cy = x + self._offset * c, y + self._offset * s
        hit = np.zeros(x.shape, dtype=bool)
        for box in self.boxes if boxes is None else boxes:
            hit |= self._overlaps(cx, cy, c, s, box)
        return hit

    def _overlaps(self, cx: np.ndarray, cy: np.ndarray, c: np.ndarray, s: np.ndarray,
                  box: Box) -> np.ndarray:
        """Separating-axis test of bars (centres cx, cy; axes (c, s)) against one footprint."""
        bc, bs = math.cos(box.yaw), math.sin(box.yaw)
        bx, by = box.size[0] / 2.0, box.size[1] / 2.0
        dx, dy = cx - box.center[0], cy - box.center[1]
        overlap = np.hypot(dx, dy) <= self.reach + math.hypot(bx, by)  # rejects far bars
        for ax, ay in ((c, s), (-s, c), (bc, bs), (-bs, bc)):
            bar = (self._half_length * np.abs(ax * c + ay * s)
                   + self._half_width * np.abs(-ax * s + ay * c))
            footprint = bx * np.abs(ax * bc + ay * bs) + by * np.abs(-ax * bs + ay * bc)
            overlap &= np.abs(dx * ax + dy * ay) <= bar + footprint
        return overlap
