"""What the executor reports about a goal: the values of one /poke_executor/status."""
from __future__ import annotations

import math
from dataclasses import dataclass

from poke_interfaces_py.domain import ExecutorState


@dataclass(frozen=True)
class ExecutionReport:
    """The values of one /poke_executor/status, in publication order; defaults mean IDLE.

    The first eight fields are SPEC §5's keys; then which goal the report is about
    (position and tolerance), how far the object is from it, why it failed (if it did), and
    the estimate of the object's friction and mass (SPEC §5's additions). Unknown numbers
    are NaN.
    """

    state: ExecutorState = ExecutorState.IDLE
    reason: str = ''
    pokes_executed: int = 0
    replans: int = 0
    planning_time_s: float = 0.0
    execution_time_s: float = 0.0
    position_error_m: float = math.nan
    yaw_error_rad: float = math.nan
    task_time_s: float = 0.0
    goal_x: float = math.nan
    goal_y: float = math.nan
    goal_tolerance_m: float = math.nan
    goal_distance_m: float = math.nan
    failure: str = ''  # a FailureCause value once FAILED
    friction_estimate: float = math.nan
    friction_estimate_std: float = math.nan
    mass_estimate: float = math.nan
    mass_estimate_std: float = math.nan
