"""What the executor's goal worker and its two clients share: how a goal ends, how it waits.

The worker runs one goal at a time and blocks only in `Wait`s: bounded waits on the node's
condition, woken by the callbacks that record what arrived. A wait ends the goal
(`GoalEnded`) when it is canceled or preempted, when its time is up, or when the arm driver
has gone silent; the planner and driver clients raise `GoalEnded` themselves for what they
find wrong (no answer, an unusable plan, a failed strike).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, TypeVar

from poke_interfaces_py.domain import ExecutorState, FailureCause

T = TypeVar('T')


class GoalEnded(Exception):
    """Ends the goal in progress as FAILED (with its cause) or CANCELED, with a reason."""

    def __init__(self, state: ExecutorState, reason: str,
                 cause: FailureCause = FailureCause.INTERNAL) -> None:
        super().__init__(reason)
        self.state = state
        self.reason = reason
        self.cause = cause


class Wait(Protocol):
    def __call__(self, ready: Callable[[], T | None], deadline: float,
                 timeout_reason: str | None) -> T | None:
        """`ready()`'s first non-None value, checked whenever something arrives, until the
        monotonic `deadline`; then GoalEnded(FAILED, `timeout_reason`), or None if that is
        None. Raises GoalEnded whenever the goal must stop."""
