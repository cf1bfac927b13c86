"""The fastest feasible strike by striking cell and direction bin, for the pokes-to-go map.

The map asks about millions of strikes (every data-set poke from every cell at every yaw).
`StrikeGrid` answers them by table lookup: per 5 mm striking cell and 5° direction bin, the
strike speed map's limit, or 0 where `HandClearance` (its bar shrunk by the grid's rounding,
so the grid never refuses a strike the exact test allows) puts the hand into an obstacle.
Cells are aligned with the map's 2 cm cells, so a strike's cell is the start cell's index
plus a whole-number offset per poke, with no trigonometry per strike. Built once per
scenario (a few tenths of a second); the planners' own candidates use the exact models.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from poke_interfaces_py.scenario import Box, Table
from poke_planner.planning.models.hand_clearance import (
    BEHIND, FOLLOW_THROUGH, HALF_WIDTH, HandClearance,
)
from poke_planner.planning.models.strike_speed_map import StrikeSpeedMap
from poke_planner.planning.models.table_grid import TableGrid

RESOLUTION = 0.005  # m per striking cell
DIRECTIONS = 72  # strike direction bins (5 degrees)


class StrikeGrid:
    """Fastest feasible strike speed (m/s, 0: none) per striking cell and direction bin."""

    def __init__(self, table: Table, boxes: Sequence[Box], speed_map: StrikeSpeedMap,
                 d_extend: float) -> None:
        self.table = table
        grid = TableGrid.over(table, RESOLUTION)
        self.nx, self.ny, x, y = grid.nx, grid.ny, grid.x, grid.y
        # A point is at most half a cell diagonal from its cell's centre and a direction half a
        # bin from its bin's (a turn about the striking point): no point of the bar moves by
        # more than that, so the shrunk bar read from the grid lies inside the exact one.
        bin_half = math.pi / DIRECTIONS
        rounding = (RESOLUTION / math.sqrt(2.0)
                    + math.hypot(HALF_WIDTH, max(BEHIND, d_extend + FOLLOW_THROUGH)) * bin_half)
        hand = HandClearance(boxes, d_extend, shrink=rounding)
        near = [np.flatnonzero(np.hypot(x - box.center[0], y - box.center[1])
                               <= hand.reach + math.hypot(*box.size[:2]) / 2.0) for box in boxes]
        self.speeds = np.empty((DIRECTIONS, self.nx * self.ny), dtype=np.float32)
        for k in range(DIRECTIONS):
            yaw = self.direction(k)
            self.speeds[k] = speed_map.max_speed(x, y, np.full(len(x), yaw))
            for box, cells in zip(boxes, near):  # only cells near a box can be blocked by it
                blocked = hand.blocked(x[cells], y[cells], yaw, (box,))
                self.speeds[k, cells[blocked]] = 0.0

    @staticmethod
    def direction(k: int) -> float:
        return -math.pi + 2.0 * math.pi * k / DIRECTIONS

    @staticmethod
    def direction_bin(yaw: np.ndarray) -> np.ndarray:
        return np.rint((np.asarray(yaw) + math.pi) / (2.0 * math.pi / DIRECTIONS)).astype(int) \
            % DIRECTIONS

    def max_speed(self, i: np.ndarray, j: np.ndarray, direction_bin: np.ndarray) -> np.ndarray:
        """The grid's value at striking cells (i, j) (0 off the table) and direction bins."""
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        cell = np.where(inside, i * self.ny + j, 0)
        return np.where(inside, self.speeds[direction_bin, cell], 0.0)
