"""Planner parameters, with the defaults of config/planner.yaml (documented there)."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any


@dataclass(frozen=True)
class PlannerSettings:
    """Every tunable of PokeRRT and PokeRRT*; see config/planner.yaml for their meaning."""

    goal_bias: float = 0.3
    cone_half_angle_deg: float = 35.0
    contour_samples: int = 24
    corner_margin: float = 0.01
    d_extend: float = 0.03
    speed_min: float = 0.3
    speed_max: float = 1.0
    speeds_per_point: int = 3
    goal_tolerance: float = 0.05
    time_budget_s: float = 240.0
    max_nodes: int = 5000
    seed: int = 0
    yaw_weight: float = 0.1
    sample_margin: float = 0.05
    obstacle_clearance: float = 0.005
    arm_reach: float = 0.85
    max_slide: float = 0.25
    # PokeRRT* only
    dataset_size: int = 300
    delta_q_proposals: int = 8
    refine_time_s: float = 2.0
    rewire_radius_fraction: float = 0.25

    def __post_init__(self) -> None:
        problems = []
        if not 0.0 <= self.goal_bias <= 1.0:
            problems.append(f'goal_bias must be in [0, 1], got {self.goal_bias}')
        if not 0.0 < self.cone_half_angle_deg <= 90.0:
            problems.append(f'cone_half_angle_deg must be in (0, 90], got {self.cone_half_angle_deg}')
        if not 0.0 < self.speed_min <= self.speed_max:
            problems.append(f'need 0 < speed_min <= speed_max, got {self.speed_min}, {self.speed_max}')
        for name in ('contour_samples', 'speeds_per_point', 'max_nodes', 'dataset_size'):
            if getattr(self, name) < 1:
                problems.append(f'{name} must be at least 1, got {getattr(self, name)}')
        for name in ('d_extend', 'goal_tolerance', 'time_budget_s', 'arm_reach', 'max_slide'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                problems.append(f'{name} must be a positive number, got {value}')
        if problems:
            raise ValueError('; '.join(problems))

    @property
    def cone_half_angle(self) -> float:
        return math.radians(self.cone_half_angle_deg)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def with_values(self, values: dict[str, Any]) -> PlannerSettings:
        """A copy with `values` applied; unknown names raise ValueError."""
        unknown = sorted(set(values) - set(self.names()))
        if unknown:
            raise ValueError(f'unknown planner settings: {", ".join(unknown)}')
        return replace(self, **values)
