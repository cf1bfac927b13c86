"""How many pokes the object still needs from each table position: value iteration on a model.

Distance left is a poor guide where the arm is weak: in S6 the goal lies beyond robot 1's
reach, and pokes aimed straight at it are radial, slow and short, so a search that follows
the distance creeps up to the edge of the reach and stops there. What matters is from where
a poke the arm can make lands in the goal, and from where a poke lands there, and so on.
`PokesToGoMap` answers that on a coarse grid, before the search starts, with the random-poke
data set as the motion model (displacements in the object's frame), the strike grid as the
arm's limits (the strike speed map, and the hand clearance for strikes beside obstacles),
and the goal distance field as the obstacle map. States are (yaw bin, cell):
which pokes the arm can make depends on which way the object faces. Predictions are coarse
(2 cm, 22.5°), so the map is a guide for choosing what to simulate, not a bound.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import GoalRegion, Table
from poke_planner.planning.models.goal_distance import GoalDistanceField
from poke_planner.planning.models.poke_dataset import PokeDataset
from poke_planner.planning.models.strike_grid import RESOLUTION as STRIKE_CELL, StrikeGrid
from poke_planner.planning.models.strike_speed_map import RADII
from poke_planner.planning.models.table_grid import TableGrid

RESOLUTION = 0.02  # m per cell
YAWS = 16  # object yaw bins (22.5°): the state is (yaw bin, cell)
REACH_WITH_OBJECT = RADII[-1] + 0.15  # m: a striking point is within 0.15 m of the centre
MAX_POKES = 20  # value iteration stops here; cells needing more count as unreachable
UNREACHED = 255  # a byte count that stands for "no poke sequence found"


class MapStopped(Exception):
    """Building a map was stopped (the request it was for was cancelled or ran out of time)."""


class PokesToGoMap:
    """Fewest predicted pokes from each pose to the goal region (inf: none found)."""

    def __init__(self, table: Table, goal: GoalRegion, field: GoalDistanceField,
                 dataset: PokeDataset, strikes: StrikeGrid, base: tuple[float, float, float],
                 d_extend: float, speed_margin: float,
                 stop: Callable[[], bool] | None = None) -> None:
        """Builds the map (1-2 s for S1): MapStopped as soon as `stop()` says so (it is asked
        every yaw bin and every sweep, a tenth of a second apart)."""
        self._table = table
        self._stop = stop
        grid = TableGrid.over(table, RESOLUTION)
        self._nx, self._ny, cx, cy = grid.nx, grid.ny, grid.x, grid.y
        cells = self._nx * self._ny
        in_goal = np.hypot(cx - goal.position[0], cy - goal.position[1]) <= goal.tolerance
        self._pokes = np.full((YAWS, cells), np.inf)
        self._pokes[:, in_goal] = 0.0
        # Only cells the object may occupy and from which robot 1 may reach it start a poke.
        self._starts = np.flatnonzero(np.isfinite(field.distance(cx, cy))
                                      & (np.hypot(cx - base[0], cy - base[1]) <= REACH_WITH_OBJECT))
        si, sj = grid.i[self._starts, None], grid.j[self._starts, None]
        sx0, sy0 = cx[self._starts], cy[self._starts]
        # Map cells are a whole number of strike cells: a point at offset o from a map cell's
        # centre lies in strike cell ratio * i + floor((RESOLUTION / 2 + o) / strike cell).
        ratio = round(RESOLUTION / STRIKE_CELL)
        # A poke is usable where its speed is speed_margin below the limit.
        needed = dataset.rows[:, 1] / (1.0 - speed_margin)
        # Per yaw bin: the state (yaw bin, cell) each poke from each start cell leads to
        # (-1: into the goal, -2: unusable).
        landings = []
        for k in range(YAWS):
            self._check_stop()
            origin = PlanarPose(0.0, 0.0, self._yaw(k))
            moved = dataset.predict(origin)
            striking_x, striking_y, direction = dataset.strikes(origin, d_extend)
            di = np.floor((RESOLUTION / 2.0 + striking_x) / STRIKE_CELL).astype(int)
            dj = np.floor((RESOLUTION / 2.0 + striking_y) / STRIKE_CELL).astype(int)
            usable = needed <= strikes.max_speed(ratio * si + di, ratio * sj + dj,
                                              strikes.direction_bin(direction))
            starts, pokes = np.nonzero(usable)
            clear = field.slide_is_clear(sx0[starts], sy0[starts], moved[pokes, 0],
                                         moved[pokes, 1])
            starts, pokes = starts[clear], pokes[clear]
            li = si[starts, 0] + np.floor(0.5 + moved[pokes, 0] / RESOLUTION).astype(int)
            lj = sj[starts, 0] + np.floor(0.5 + moved[pokes, 1] / RESOLUTION).astype(int)
            on_grid = (li >= 0) & (li < self._nx) & (lj >= 0) & (lj < self._ny)
            reached = np.hypot(sx0[starts] + moved[pokes, 0] - goal.position[0],
                               sy0[starts] + moved[pokes, 1] - goal.position[1]) <= goal.tolerance
            state = self._yaw_bin(moved[pokes, 2]) * cells + li * self._ny + lj
            landing = np.full(usable.shape, -2, dtype=np.int32)
            landing[starts, pokes] = np.where(reached, -1, np.where(on_grid, state, -2))
            landings.append(landing)
        self._iterate(landings)

    def _check_stop(self) -> None:
        if self._stop is not None and self._stop():
            raise MapStopped

    @staticmethod
    def _yaw(k: int) -> float:
        return -math.pi + 2.0 * math.pi * k / YAWS

    @staticmethod
    def _yaw_bin(yaw: np.ndarray) -> np.ndarray:
        return np.round((np.asarray(yaw) + math.pi) / (2.0 * math.pi / YAWS)).astype(int) % YAWS

    def _cell(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Flat cell index of each position (-2 off the grid)."""
        i = np.floor((x - self._table.x_min) / RESOLUTION).astype(int)
        j = np.floor((y - self._table.y_min) / RESOLUTION).astype(int)
        inside = (i >= 0) & (i < self._nx) & (j >= 0) & (j < self._ny)
        return np.where(inside, i * self._ny + j, -2)

    def _iterate(self, landings: list[np.ndarray]) -> None:
        """Bellman updates pokes(s) = 1 + min over feasible pokes of pokes(landing), where
        `landings[k]` holds the landing state of each poke from each start cell at yaw bin k.
        Every poke counts one, so this is a breadth-first search: a state's count is final
        the first time it is finite, and each sweep only revisits the states still unreached.
        Counts are bytes (UNREACHED for inf; they never exceed MAX_POKES): the gathers over
        millions of landings dominate, and bytes read and compare faster than floats."""
        pokes = np.where(np.isfinite(self._pokes), self._pokes, UNREACHED).astype(np.uint8)
        for _ in range(MAX_POKES):
            self._check_stop()
            # Index -1 (into the goal) reads 0, index -2 (unusable) reads UNREACHED.
            extended = np.concatenate([pokes.ravel(), np.array([UNREACHED, 0], dtype=np.uint8)])
            changed = False
            for k, landing in enumerate(landings):
                open_ = np.flatnonzero(pokes[k, self._starts] == UNREACHED)
                if open_.size == 0:
                    continue
                best = extended[landing[open_]].min(axis=1)
                reached = best != UNREACHED
                changed |= bool(reached.any())
                pokes[k, self._starts[open_[reached]]] = best[reached] + 1
            if not changed:
                break
        self._pokes = np.where(pokes == UNREACHED, np.inf, pokes.astype(float))

    def pokes_to_go(self, x: np.ndarray | float, y: np.ndarray | float,
                    yaw: np.ndarray | float) -> np.ndarray:
        """Predicted fewest pokes from each pose (0 in the goal, inf: none found)."""
        cell = self._cell(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        value = self._pokes[self._yaw_bin(yaw), np.maximum(cell, 0)]
        return np.where(cell >= 0, value, np.inf)
