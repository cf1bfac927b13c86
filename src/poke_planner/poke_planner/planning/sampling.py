"""Sampling q_rand in the object's configuration space C = (x, y, yaw)."""
from __future__ import annotations

import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import GoalRegion, Table

MAX_REJECTIONS = 1000  # uniform samples drawn at most per q_rand to land one within reach


class ConfigurationSampler:
    """Draws q_rand: the goal (random yaw) with probability goal_bias, else uniform in the
    workspace: the table within `reach` of robot 1's base, where a poke can still act on the
    object. Beyond it a sample only drags the tree's frontier towards poses no poke leaves
    (most of S6's table); the goal there is still sampled through the goal bias."""

    def __init__(self, table: Table, goal: GoalRegion, goal_bias: float, margin: float,
                 rng: np.random.Generator, base: tuple[float, float], reach: float) -> None:
        self.table, self.goal, self.goal_bias, self.margin, self.rng = table, goal, goal_bias, margin, rng
        self.base, self.reach = base, reach

    def sample(self) -> tuple[PlanarPose, bool]:
        """A sample and whether it is the goal sample."""
        yaw = float(self.rng.uniform(-math.pi, math.pi))
        if self.rng.random() < self.goal_bias:
            return PlanarPose(self.goal.position[0], self.goal.position[1], yaw), True
        t, m = self.table, self.margin
        for _ in range(MAX_REJECTIONS):
            x = float(self.rng.uniform(t.x_min + m, t.x_max - m))
            y = float(self.rng.uniform(t.y_min + m, t.y_max - m))
            if math.hypot(x - self.base[0], y - self.base[1]) <= self.reach:
                break
        return PlanarPose(x, y, yaw), False  # (a table sample if none fell within reach)
