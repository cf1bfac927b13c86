"""Resting poses under a divider's lintel from which no poke of robot 1 moves the object.

A box that stops inside a tunnel, under the lintel, can be a dead end: the arm comes down
from above, and a strike from either side of the wall sweeps its links into the lintel or the
wall. Where that happens depends on the box's yaw and the arm's links, not on a footprint
alone: in S5 (box 9 x 14 cm, wall 4 cm thick, lintel at 8 cm), struck at the fastest feasible
speed from 48 points around its contour, a box at yaw 0 could be moved from everywhere in
the tunnel but its centre line (y = 0), one at yaw pi/4 from nowhere within 4 cm of it, one at
yaw pi/2 from nowhere within 2 cm; under a tunnel 2 cm higher the bands were up to 2 cm wider.
Stack runs lost S5 goals and generated tunnel tables to boxes left there (OUT_OF_REACH).

So the simulator decides, for poses whose footprint meets a lintel's: `traps` strikes the
object from points all around its contour, each at the fastest speed the planner would plan
there, and the pose is a trap if none moves it. The answer is kept per cell (CELL, and
YAW_BINS over half a turn: a box is the same box turned by pi) for the planner's life: it is
the arm's geometry, the same for every request and object estimate, and a cell costs 10-30 ms
to decide. A planner never adds a node in a trap (outside the goal region), and a start in
one is answered at once (`unmovable`) instead of after hundreds of pokes the arm cannot make.

Only the nominal landing is checked. Checking a poke's landings under the robustness samples
too (a stickier box stopping in a trap, as `robustness` checks the reach) was built and
measured: in the table benchmark's S5 (20 trials, the same draws, side by side) it succeeded
in 16 against 17 without it, took twice as long for the first plan, and one of its trials
still ended in a trap.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import convex_polygons_overlap, perimeter, rectangle_corners
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.actions import contact_at, feasible_strikes, speed_range
from poke_planner.planning.models.hand_clearance import HandClearance
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings

CONTOUR_POINTS = 24
"""Contour points (evenly spaced by arc length) struck to tell whether a pose is a trap."""

BATCH = 8
"""Contour points tried at a time (spread around the contour): the first strike that moves
the object decides."""

CELL = 0.01
"""Position cell (m) of the remembered answers."""

YAW_BINS = 16
"""Yaw bins over half a turn (11.25 degrees each) of the remembered answers."""


class TunnelTraps:
    """Which poses under the scenario's lintels no poke of robot 1 can move the object from."""

    def __init__(self, scenario: Scenario, settings: PlannerSettings,
                 hand_clearance: HandClearance, rollouts: Rollouts, min_progress: float) -> None:
        """`min_progress`: the least a poke must move the object to count (m)."""
        self._lintels = [box.corners() for box in scenario.static_boxes() if box.base_z > 0.0]
        self._object, self._settings = scenario.object, settings
        self._hand_clearance, self._rollouts = hand_clearance, rollouts
        self._min_progress = min_progress
        self._known: dict[tuple[int, int, int], bool] = {}  # cell -> trap; lintel cells only

    def near(self, pose: PlanarPose) -> bool:
        """Whether the object's footprint at `pose` meets a lintel's."""
        if not self._lintels:
            return False
        footprint = rectangle_corners((pose.x, pose.y), self._object.size[:2], pose.yaw)
        return any(convex_polygons_overlap(footprint, lintel) for lintel in self._lintels)

    def traps(self, pose: PlanarPose) -> bool:
        """Whether the object resting at `pose` is under a lintel and no poke moves it (as
        decided at the centre of its cell)."""
        if not self.near(pose):
            return False
        half_turn = (pose.yaw % math.pi) / math.pi
        cell = (round(pose.x / CELL), round(pose.y / CELL), round(half_turn * YAW_BINS) % YAW_BINS)
        if cell not in self._known:
            centre = PlanarPose(cell[0] * CELL, cell[1] * CELL, cell[2] * math.pi / YAW_BINS)
            self._known[cell] = not self._movable(centre)
        return self._known[cell]

    def _movable(self, pose: PlanarPose) -> bool:
        """Whether a strike at one of CONTOUR_POINTS, at the fastest speed planned there,
        leaves the object valid and moved."""
        settings, size = self._settings, self._object.size
        contacts = [contact for contact in (
            contact_at(pose, size, float(s), settings.corner_margin)
            for s in np.linspace(0.0, perimeter(size), CONTOUR_POINTS, endpoint=False))
            if contact is not None]
        batches = -(-len(contacts) // BATCH)
        for batch in range(batches):  # each batch spread around the whole contour
            strikes = feasible_strikes(pose, contacts[batch::batches],
                                       self._object.half_height, settings.d_extend,
                                       self._hand_clearance, self._rollouts)
            pokes = [(pose, dataclasses.replace(probe, speed=speeds[1])) for probe, speeds in
                     ((probe, speed_range(limit, settings)) for probe, limit in strikes)
                     if speeds is not None]
            if any(outcome.ok and outcome.final_pose.distance_to(pose) >= self._min_progress
                   for outcome in self._rollouts.outcomes(pokes)):
                return True
        return False
