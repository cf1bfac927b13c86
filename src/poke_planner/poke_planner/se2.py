"""The object's configuration space C = (x, y, yaw): distance and sampling."""
from __future__ import annotations

import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose, wrap_angle
from poke_interfaces_py.scenario import GoalRegion, Table


def distance(a: PlanarPose, b: PlanarPose, yaw_weight: float) -> float:
    """Weighted SE(2) distance: sqrt(dx^2 + dy^2 + (w * dyaw)^2), w in metres per radian."""
    dyaw = wrap_angle(a.yaw - b.yaw)
    return math.sqrt((a.x - b.x) ** 2 + (a.y - b.y) ** 2 + (yaw_weight * dyaw) ** 2)


def distances_to(xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, target: PlanarPose,
                 yaw_weight: float) -> np.ndarray:
    """Vectorised `distance` from many poses to `target` (for nearest-neighbour queries)."""
    dyaw = (yaws - target.yaw + math.pi) % (2.0 * math.pi) - math.pi
    return np.sqrt((xs - target.x) ** 2 + (ys - target.y) ** 2 + (yaw_weight * dyaw) ** 2)


class ConfigurationSampler:
    """Draws q_rand: the goal (random yaw) with probability goal_bias, else uniform on the table."""

    def __init__(self, table: Table, goal: GoalRegion, goal_bias: float, margin: float,
                 rng: np.random.Generator) -> None:
        self.table, self.goal, self.goal_bias, self.margin, self.rng = table, goal, goal_bias, margin, rng

    def sample(self) -> tuple[PlanarPose, bool]:
        """A sample and whether it is the goal sample."""
        yaw = float(self.rng.uniform(-math.pi, math.pi))
        if self.rng.random() < self.goal_bias:
            return PlanarPose(self.goal.position[0], self.goal.position[1], yaw), True
        t, m = self.table, self.margin
        return PlanarPose(float(self.rng.uniform(t.x_min + m, t.x_max - m)),
                          float(self.rng.uniform(t.y_min + m, t.y_max - m)), yaw), False
