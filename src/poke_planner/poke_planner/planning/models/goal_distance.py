"""How far the object still has to travel to the goal, around obstacles: a distance field.

informed PokeRRT's informed choices (which node to extend towards the goal, which Δq proposal to
simulate, which plans branch and bound can drop) need "distance left to the goal region".
Straight-line distance is blind to obstacles: in S2, S3 and S5 it leads the search into the
obstacle between start and goal. The field holds the shortest grid path (16 neighbours: the
8 adjacent cells and the knight's moves) from each cell to the goal region through cells where
the object's centre may lie, computed once per goal by Dijkstra's algorithm.

The object is treated as its inscribed disc (radius half its shorter side): every pose whose
footprint is clear of the obstacles has its centre at least that far from them, so the field
never overestimates the true distance left by more than the grid path's error (under 3 % with
16 neighbours) — close enough to a lower bound for the planner's branch and bound, which
divides it by 1.2 times the longest poke.
"""
from __future__ import annotations

import heapq
import math

import numpy as np

from poke_interfaces_py.scenario import Box, GoalRegion, Scenario

RESOLUTION = 0.01  # m per grid cell
_STEPS = [(di, dj, math.hypot(di, dj)) for di in range(-2, 3) for dj in range(-2, 3)
          if (di or dj) and math.gcd(di, dj) == 1]  # 8 neighbours and 8 knight's moves


class GoalDistanceField:
    """Obstacle-aware distance (m) from object positions to the goal region of one scenario."""

    def __init__(self, scenario: Scenario, goal: GoalRegion, resolution: float = RESOLUTION) -> None:
        table, spec = scenario.table, scenario.object
        self.resolution = resolution
        self._origin = (table.x_min, table.y_min)
        xs = table.x_min + resolution * (np.arange(round((table.x_max - table.x_min) / resolution)) + 0.5)
        ys = table.y_min + resolution * (np.arange(round((table.y_max - table.y_min) / resolution)) + 0.5)
        gx, gy = np.meshgrid(xs, ys, indexing='ij')
        # Clearance of each cell centre: its distance to the table edge or the nearest obstacle.
        clearance = np.minimum.reduce([gx - table.x_min, table.x_max - gx,
                                       gy - table.y_min, table.y_max - gy])
        for box in scenario.static_boxes():
            if box.base_z < spec.size[2]:
                clearance = np.minimum(clearance, _distance_to_box(box, gx, gy))
        self._clearance = clearance
        # Predicted slides keep the object's centre this far from obstacles: halfway between the
        # inscribed and the circumscribed radius, since its yaw along the slide is unknown.
        self.slide_radius = (min(spec.size[0], spec.size[1]) + math.hypot(*spec.size[:2])) / 4.0
        # A cell is blocked only when its centre is clearly within the inscribed radius of an
        # obstacle or the edge: the tolerance of one cell keeps the field optimistic there.
        free = clearance >= min(spec.size[0], spec.size[1]) / 2.0 - resolution
        in_goal = np.hypot(gx - goal.position[0], gy - goal.position[1]) <= goal.tolerance
        self._distance = _dijkstra(free | in_goal, in_goal, resolution)

    def distance(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Distance left to the goal region from each position (inf: blocked or off the grid)."""
        return self._read(self._distance, x, y, np.inf)

    def clear(self, x: np.ndarray | float, y: np.ndarray | float, radius: float) -> np.ndarray:
        """Whether each position is at least `radius` from every obstacle and the table edge."""
        return self._read(self._clearance, x, y, -np.inf) >= radius

    def slide_is_clear(self, x: np.ndarray, y: np.ndarray, dx: np.ndarray,
                       dy: np.ndarray) -> np.ndarray:
        """Whether a straight slide by (dx, dy) from (x, y) keeps `slide_radius` clear, checked
        at a quarter, half, three quarters and the end of the way."""
        clear = np.ones(np.broadcast_shapes(np.shape(x), np.shape(dx)), dtype=bool)
        for fraction in (0.25, 0.5, 0.75, 1.0):
            clear &= self.clear(x + fraction * dx, y + fraction * dy, self.slide_radius)
        return clear

    def _read(self, grid: np.ndarray, x: np.ndarray | float, y: np.ndarray | float,
              outside: float) -> np.ndarray:
        i = np.floor((np.asarray(x, dtype=float) - self._origin[0]) / self.resolution).astype(int)
        j = np.floor((np.asarray(y, dtype=float) - self._origin[1]) / self.resolution).astype(int)
        inside = (i >= 0) & (i < grid.shape[0]) & (j >= 0) & (j < grid.shape[1])
        return np.where(inside, grid[np.where(inside, i, 0), np.where(inside, j, 0)], outside)


def _distance_to_box(box: Box, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Distance from each point to the footprint of `box` (0 inside)."""
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    dx, dy = xs - box.center[0], ys - box.center[1]
    u = np.abs(c * dx + s * dy) - box.size[0] / 2.0
    v = np.abs(-s * dx + c * dy) - box.size[1] / 2.0
    return np.hypot(np.maximum(u, 0.0), np.maximum(v, 0.0))


def _dijkstra(free: np.ndarray, sources: np.ndarray, step: float) -> np.ndarray:
    """Shortest grid path length through `free` cells from any `sources` cell."""
    distance = np.full(free.shape, np.inf)
    distance[sources] = 0.0
    queue = [(0.0, int(i), int(j)) for i, j in zip(*np.nonzero(sources))]
    heapq.heapify(queue)
    rows, cols = free.shape
    while queue:
        d, i, j = heapq.heappop(queue)
        if d > distance[i, j]:
            continue
        for di, dj, length in _STEPS:
            a, b = i + di, j + dj
            if 0 <= a < rows and 0 <= b < cols and free[a, b]:
                candidate = d + length * step
                if candidate < distance[a, b]:
                    distance[a, b] = candidate
                    heapq.heappush(queue, (candidate, a, b))
    return distance
