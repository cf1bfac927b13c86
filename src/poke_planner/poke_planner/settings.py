"""Planner parameters, with the defaults of config/planner.yaml (documented there)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any


def _setting(default: Any, description: str) -> Any:
    """A field with its `description` (metadata), which planner_node gives its parameter."""
    return field(default=default, metadata={'description': description})


@dataclass(frozen=True)
class PlannerSettings:
    """Every tunable of PokeRRT and PokeRRT*; see config/planner.yaml for their meaning."""

    goal_bias: float = _setting(
        0.3,
        'probability that q_rand is the goal instead of a uniform sample of the table within '
        'robot 1\'s reach, in [0, 1]')
    cone_half_angle_deg: float = _setting(
        35.0,
        'half angle of the cone behind the object, seen from q_rand, in which contact points are '
        'kept (degrees, (0, 90])')
    contour_samples: int = _setting(
        24,
        'contour points sampled per extension, before the cone and corner filters')
    corner_margin: float = _setting(
        0.01,
        'contact points closer than this to a corner of the object are dropped (m)')
    d_extend: float = _setting(
        0.03,
        'distance of the striking point outside the contour along the outward normal (m)')
    speed_min: float = _setting(0.3, 'slowest end-effector strike speed (m/s)')
    speed_max: float = _setting(1.0, 'fastest end-effector strike speed (m/s)')
    speed_margin: float = _setting(
        0.05,
        'fraction below the fastest feasible speed that planned strikes keep, so a poke '
        're-anchored to a slightly different resting pose stays within the joint limits')
    speeds_per_point: int = _setting(
        3,
        'strike speeds tried per kept contact point (the first is the fastest feasible one)')
    goal_tolerance: float = _setting(
        0.05,
        'goal region radius used when a request gives tolerance <= 0 (m)')
    time_budget_s: float = _setting(
        240.0,
        'wall-clock planning budget per request (s); TIMEOUT when it runs out')
    max_nodes: int = _setting(
        5000,
        'node limit of the planning graph per request; NO_PLAN when it is reached')
    seed: int = _setting(
        0,
        'seed of the random generator; every request uses it, so the same request gives the same '
        'plan')
    yaw_weight: float = _setting(
        0.2,
        'weight of the yaw difference in the SE(2) distance sqrt(dx^2 + dy^2 + (w dyaw)^2) '
        '(m/rad)')
    sample_margin: float = _setting(
        0.05,
        'uniform samples of q_rand keep this far inside the table edges (m)')
    obstacle_clearance: float = _setting(
        0.005,
        'the object footprint is grown by this much when tested against obstacles (m)')
    arm_reach: float = _setting(
        0.85,
        'reach of robot 1 from its base: starts whose nearest contour point is farther are '
        'refused (m)')
    max_slide: float = _setting(
        0.25,
        'farthest a single poke slides the object: goals farther than reach + this are refused '
        '(m)')
    max_extension_failures: int = _setting(
        8,
        'a node whose extension fails this many times in a row is no longer chosen as nearest')
    # PokeRRT* only
    dataset_size: int = _setting(
        300,
        'PokeRRT* only: random pokes simulated for the displacement data set')
    delta_q_proposals: int = _setting(
        12,
        'PokeRRT* only: data-set predictions re-simulated per extension (closest to q_rand, '
        'or fewest predicted pokes to go for the goal sample)')
    star_goal_bias: float = _setting(
        0.5,
        'PokeRRT* only: probability that q_rand is the goal, in [0, 1]; its goal samples run '
        'the informed best-first expansion')
    refine_time_s: float = _setting(
        2.0,
        'PokeRRT* only: longest time spent after the first solution looking for fewer pokes '
        '(s); the search stops sooner once the plan has as few pokes as the poke model predicts')
    refine_goal_bias: float = _setting(
        0.9,
        'PokeRRT* only: star_goal_bias while refining, in [0, 1]')
    rewire_radius_fraction: float = _setting(
        0.2,
        'PokeRRT* only: rewiring radius as a fraction of the mean random-poke displacement')

    def __post_init__(self) -> None:
        problems = []
        for name in ('goal_bias', 'star_goal_bias', 'refine_goal_bias'):
            if not 0.0 <= getattr(self, name) <= 1.0:
                problems.append(f'{name} must be in [0, 1], got {getattr(self, name)}')
        if not 0.0 < self.cone_half_angle_deg <= 90.0:
            problems.append(f'cone_half_angle_deg must be in (0, 90], got {self.cone_half_angle_deg}')
        if not 0.0 < self.speed_min <= self.speed_max:
            problems.append(f'need 0 < speed_min <= speed_max, got {self.speed_min}, {self.speed_max}')
        for name in ('contour_samples', 'speeds_per_point', 'max_nodes', 'dataset_size',
                     'max_extension_failures'):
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
