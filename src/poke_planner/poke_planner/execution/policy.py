"""When the closed loop replans and when it gives up, and how far off the plan a pose is."""
from __future__ import annotations

import math
from dataclasses import dataclass

from poke_interfaces_py.domain import PlanarPose


@dataclass(frozen=True)
class ExecutionPolicy:
    """When to replan and when to give up (the executor node's parameters)."""

    replan_position_m: float = 0.05
    replan_yaw_rad: float = math.radians(10.0)
    max_replans: int = 10

    def __post_init__(self) -> None:
        for name in ('replan_position_m', 'replan_yaw_rad'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.max_replans < 0:
            raise ValueError(f'max_replans must be >= 0, got {self.max_replans!r}')

    def off_track(self, error: TrackingError) -> bool:
        """Whether a poke left the object far enough from the plan to replan (SPEC §6)."""
        return error.position_m > self.replan_position_m or error.yaw_rad > self.replan_yaw_rad


@dataclass(frozen=True)
class TrackingError:
    """How far an observed pose is from the planned one: metres and radians in [0, pi]."""

    position_m: float = math.nan
    yaw_rad: float = math.nan

    @classmethod
    def between(cls, planned: PlanarPose, observed: PlanarPose) -> TrackingError:
        return cls(planned.distance_to(observed), planned.yaw_error_to(observed))
