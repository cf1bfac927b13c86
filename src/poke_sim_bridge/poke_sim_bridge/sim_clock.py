"""The simulated timeline the sim bridge publishes on /clock and stamps everything with.

It starts at 0 when the sim bridge starts, as a simulator's clock does, and never goes back
(a reset starts a new run, not a new timeline). While no strike's physics runs it advances
with the steady wall clock: planning, waiting and resets take the time they take. While a
strike's physics runs it advances by the steps' simulated time only, however fast they
compute: at real_time_factor 0 a strike whose motions last 2.2 s takes 2.2 s of simulated
time in a tenth of that on the wall, at 1 the physics is paced to the wall and the two agree.
`Ticker` spaces publications on that timeline, so that rates are rates of simulated time.
ROS-free; thread-safe.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable

NS_PER_S = 1_000_000_000


class SimClock:
    """Simulated time in integer nanoseconds: the wall's pace, or a strike's physics."""

    def __init__(self, wall_ns: Callable[[], int] = time.monotonic_ns) -> None:
        self._wall_ns = wall_ns
        self._lock = threading.Lock()
        self._mark_sim, self._mark_wall = 0, wall_ns()  # following the wall from here
        self._physics_start: int | None = None  # sim time the running strike's physics began
        self._physics_elapsed = 0

    def now_ns(self) -> int:
        """The simulated time now."""
        with self._lock:
            return self._now()

    def physics_step(self, elapsed_s: float) -> None:
        """A strike's physics step ended `elapsed_s` simulated seconds after the strike began:
        the first one stops the clock following the wall; it now reads that much past the
        strike's beginning (never less than before)."""
        with self._lock:
            if self._physics_start is None:
                self._physics_start = self._now()
            self._physics_elapsed = max(self._physics_elapsed, round(elapsed_s * NS_PER_S))

    def physics_ended(self) -> None:
        """The strike's physics is over (or never began): follow the wall again from here."""
        with self._lock:
            self._mark_sim, self._mark_wall = self._now(), self._wall_ns()
            self._physics_start, self._physics_elapsed = None, 0

    def _now(self) -> int:
        if self._physics_start is not None:
            return self._physics_start + self._physics_elapsed
        return self._mark_sim + self._wall_ns() - self._mark_wall


class Ticker:
    """Due once per `period_ns` of simulated time, on a grid of that period: asked at every
    physics step (240 Hz) or by a wall-clock timer, its average rate is exactly one per
    period. Not thread-safe: ask it under the caller's lock."""

    def __init__(self, period_ns: int) -> None:
        self._period = period_ns
        self._next = 0

    def due(self, now_ns: int) -> bool:
        """True once `now_ns` has reached the next grid point (then the one after is next)."""
        if now_ns < self._next:
            return False
        self._next = (now_ns // self._period + 1) * self._period
        return True
