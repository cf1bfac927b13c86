"""Which object poses are allowed: on the table and clear of obstacles (footprint tests).

The object's footprint (an oriented rectangle, grown by `clearance`) must lie on the table
and must not overlap any static box that it could hit; boxes above the object (the tunnel's
lintel) do not block it (`Box.blocks`).
"""
from __future__ import annotations

import math

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import Scenario, rectangle_corners


class PoseValidity:
    """Answers "may the object rest at this pose?" for one scenario, with a reason."""

    def __init__(self, scenario: Scenario, clearance: float = 0.0) -> None:
        self.scenario = scenario
        self.clearance = clearance
        self._boxes = scenario.static_boxes()

    def problem(self, pose: PlanarPose) -> str | None:
        """None if the pose is valid, else a sentence saying why not."""
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.yaw)):
            return 'pose contains NaN or inf'
        spec, table = self.scenario.object, self.scenario.table
        if not all(table.contains(x, y) for x, y in spec.footprint(pose)):
            return (f'object at ({pose.x:.3f}, {pose.y:.3f}) is not fully on the table '
                    f'(x in [{table.x_min}, {table.x_max}], y in [{table.y_min}, {table.y_max}])')
        grown = rectangle_corners((pose.x, pose.y), (spec.size[0] + 2 * self.clearance,
                                                     spec.size[1] + 2 * self.clearance), pose.yaw)
        for index, box in enumerate(self._boxes):
            if box.blocks(grown, spec.size[2]):
                return f'object at ({pose.x:.3f}, {pose.y:.3f}) overlaps obstacle {index + 1}'
        return None

    def is_valid(self, pose: PlanarPose) -> bool:
        return self.problem(pose) is None
