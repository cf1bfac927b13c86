"""The fastest strike robot 1 can make, by where it strikes and in which direction.

Joint 1 turns the whole arm about its vertical axis, so the joint-velocity limit of a
hand-down strike depends only on the striking point's distance r from the robot's base and on
the strike direction relative to the ray from the base, φ (radial strikes are the slowest:
about 0.6 m/s half a metre out, against 1.2 m/s across). `StrikeSpeedMap` tabulates that limit
on an (r, φ) grid with the forward model's own check (`Propagator.max_speed`, on the table
without obstacles) and interpolates it, so a planner can tell which of hundreds of candidate pokes
the arm can make without an IK solve for each. It is a prediction for ranking candidates: the
simulator still checks every poke it runs, obstacles included.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import make_poke
from poke_interfaces_py.outcome import Infeasibility
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.propagator import PropagatorFactory

RADII = np.arange(0.20, 0.92, 0.02)  # m from the base: beyond the Panda's reach at the end
ANGLES = np.radians(np.arange(-180.0, 180.0, 10.0))  # strike direction minus the ray's bearing
FINE = 4  # lookups read a grid this many times denser, interpolated from the table


class StrikeSpeedMap:
    """Interpolated fastest feasible strike speed (m/s; 0 where the arm cannot strike)."""

    def __init__(self, base: tuple[float, float, float], speeds: np.ndarray) -> None:
        if speeds.shape != (len(RADII), len(ANGLES)):
            raise ValueError(f'speed table must be {len(RADII)} x {len(ANGLES)}, got {speeds.shape}')
        self.base = base
        self.speeds = speeds

    @classmethod
    def compute(cls, scenario: Scenario, d_extend: float,
                propagators: PropagatorFactory) -> StrikeSpeedMap:
        """Tabulate robot 1's limits for strikes at the scenario object's half height."""
        bare = scenario.bare()
        base = scenario.poking_robot.base
        speeds = np.zeros((len(RADII), len(ANGLES)))
        propagator = propagators(bare)
        try:
            # The object waits behind the robot, where no strike of the grid goes.
            parked = PlanarPose(base[0] - 0.6 * math.cos(base[2]), base[1] - 0.6 * math.sin(base[2]), 0.0)
            for i, r in enumerate(RADII):
                striking = (base[0] + r * math.cos(base[2]), base[1] + r * math.sin(base[2]))
                for j, angle in enumerate(ANGLES):
                    yaw = base[2] + angle
                    direction = (math.cos(yaw), math.sin(yaw))
                    contact = (striking[0] + d_extend * direction[0],
                               striking[1] + d_extend * direction[1])
                    action = make_poke(contact, (-direction[0], -direction[1]), 1.0, d_extend,
                                       scenario.object.half_height)
                    limit = propagator.max_speed(parked, action)
                    speeds[i, j] = 0.0 if isinstance(limit, Infeasibility) else limit
        finally:
            propagator.close()
        return cls(base, speeds)

    @functools.cached_property
    def _fine(self) -> np.ndarray:
        """The table interpolated bilinearly onto a grid FINE times denser (angle wraps round),
        so that a lookup is a nearest-cell read: planners look up millions of strikes."""
        radii = np.linspace(RADII[0], RADII[-1], FINE * (len(RADII) - 1) + 1)
        angles = ANGLES[0] + (ANGLES[1] - ANGLES[0]) * np.arange(FINE * len(ANGLES)) / FINE
        u = (radii - RADII[0]) / (RADII[1] - RADII[0])
        v = (angles - ANGLES[0]) / (ANGLES[1] - ANGLES[0])
        i = np.minimum(np.floor(u).astype(int), len(RADII) - 2)[:, None]
        fu = (u - np.floor(u))[:, None]
        fu[-1] = 1.0
        j = np.floor(v).astype(int)[None, :] % len(ANGLES)
        fv = (v - np.floor(v))[None, :]
        j1 = (j + 1) % len(ANGLES)
        s = self.speeds
        return ((1 - fu) * (1 - fv) * s[i, j] + fu * (1 - fv) * s[i + 1, j]
                + (1 - fu) * fv * s[i, j1] + fu * fv * s[i + 1, j1])

    def max_speed(self, striking_x: np.ndarray, striking_y: np.ndarray,
                  direction_yaw: np.ndarray) -> np.ndarray:
        """Predicted fastest strike from each striking point along each direction (m/s)."""
        bx, by, _ = self.base
        dx, dy = np.asarray(striking_x) - bx, np.asarray(striking_y) - by
        fine = self._fine
        step_r = (RADII[1] - RADII[0]) / FINE
        step_a = (ANGLES[1] - ANGLES[0]) / FINE
        i = np.rint((np.hypot(dx, dy) - RADII[0]) / step_r).astype(int)
        j = np.rint((np.asarray(direction_yaw) - np.arctan2(dy, dx) - ANGLES[0]) / step_a).astype(int)
        inside = (i >= 0) & (i < fine.shape[0])
        # Off the grid (too close to or too far from the base) nothing is predicted feasible.
        return np.where(inside, fine[np.clip(i, 0, fine.shape[0] - 1), j % fine.shape[1]], 0.0)
