"""Where on the table each robot can strike: IK at strike height, hand pointing down.

A point counts as reachable for a robot when the hand can be placed there pointing down,
yawed along the ray from the robot's base (the natural direction to poke away from it).
"""
from __future__ import annotations

import math

import numpy as np

from poke_interfaces_py.scenario import Scenario
from poke_sim_bridge.world import PokeWorld


def reachable_mask(scenario: Scenario, robot_index: int, xs: np.ndarray,
                   ys: np.ndarray) -> np.ndarray:
    """Boolean grid, shape (len(ys), len(xs)): True where robot `robot_index` reaches."""
    height = scenario.object.half_height
    mask = np.zeros((len(ys), len(xs)), dtype=bool)
    with PokeWorld(scenario, robots='all') as world:
        arm = world.arms[robot_index]
        bx, by, _ = arm.base
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                yaw = math.atan2(y - by, x - bx)
                mask[i, j] = arm.solve_ik(np.array([x, y, height]), yaw) is not None
    return mask
