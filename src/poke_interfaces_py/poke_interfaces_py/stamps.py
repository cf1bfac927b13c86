"""Stamps that double as ids: strictly increasing per source, whatever the clock does.

The executor's plan requests (the planner echoes `start.header.stamp` as `request_id`) and
strikes (the stamp is the strike id), and the planner's plans (path and poke sequence share
a stamp, by which the executor pairs them) are told apart by their stamps. Under simulated
time a node's clock stands still between two /clock messages (and reads 0 before the first
one), so two stamps taken from it in a row can be equal. ROS-free.
"""
from __future__ import annotations

import threading


class IncreasingStamps:
    """Stamps in integer nanoseconds: the clock's time, or 1 ns after the previous stamp when
    the clock has not moved past it. A clock that went back (a restarted simulator's /clock)
    starts the stamps over from its time. Thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._clock_ns = -1  # the clock's time at the previous stamp
        self._last_ns = -1

    def stamp(self, now_ns: int) -> int:
        """A stamp for something that happens at the clock's time `now_ns`."""
        with self._lock:
            if now_ns < self._clock_ns:
                self._last_ns = -1
            self._clock_ns = now_ns
            self._last_ns = max(now_ns, self._last_ns + 1)
            return self._last_ns
