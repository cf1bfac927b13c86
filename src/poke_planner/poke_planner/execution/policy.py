"""When the closed loop replans and when it gives up, and how far off the plan a pose is."""
from __future__ import annotations

import math
from dataclasses import dataclass

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import carry_pose
from poke_interfaces_py.scenario import GoalRegion


@dataclass(frozen=True)
class ExecutionPolicy:
    """When to replan and when to give up (the executor node's parameters)."""

    replan_position_m: float = 0.05
    replan_yaw_rad: float = math.radians(10.0)
    max_replans: int = 10
    last_poke_margin_m: float = 0.0  # 0: the last poke is sent like any other

    def __post_init__(self) -> None:
        for name in ('replan_position_m', 'replan_yaw_rad'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.max_replans < 0:
            raise ValueError(f'max_replans must be >= 0, got {self.max_replans!r}')
        if not (math.isfinite(self.last_poke_margin_m) and self.last_poke_margin_m >= 0.0):
            raise ValueError('last_poke_margin_m must be a number >= 0, got '
                             f'{self.last_poke_margin_m!r}')

    def off_track(self, error: TrackingError) -> bool:
        """Whether a poke left the object far enough from the plan to replan (SPEC §6)."""
        return error.position_m > self.replan_position_m or error.yaw_rad > self.replan_yaw_rad

    def last_poke_misses(self, planned: PlanarPose, landing: PlanarPose,
                         observed: PlanarPose, goal: GoalRegion) -> bool:
        """Whether the plan's last poke, planned from `planned` to land at `landing`, sent
        from `observed` instead (it moves with the object), is predicted to land less than
        last_poke_margin_m inside the goal region: the object's offset from the plan carries
        over to where it lands, and a miss there may leave it beyond reach. Always False
        with a margin of 0."""
        if self.last_poke_margin_m == 0.0:
            return False
        predicted = carry_pose(landing, planned, observed)
        return not goal.contains(predicted, goal.tolerance - min(self.last_poke_margin_m,
                                                                  goal.tolerance / 2.0))


@dataclass(frozen=True)
class TrackingError:
    """How far an observed pose is from the planned one: metres and radians in [0, pi]."""

    position_m: float = math.nan
    yaw_rad: float = math.nan

    @classmethod
    def between(cls, planned: PlanarPose, observed: PlanarPose) -> TrackingError:
        return cls(planned.distance_to(observed), planned.yaw_error_to(observed))
