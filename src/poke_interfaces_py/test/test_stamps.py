"""Stamps that are ids stay distinct when a simulated clock stands still or restarts."""
import pytest

from poke_interfaces_py.stamps import IncreasingStamps

pytestmark = pytest.mark.unit


def test_a_running_clock_gives_its_own_time():
    stamps = IncreasingStamps()
    assert [stamps.stamp(t) for t in (0, 10, 25)] == [0, 10, 25]


def test_a_clock_that_stands_still_gives_stamps_a_nanosecond_apart():
    stamps = IncreasingStamps()
    assert [stamps.stamp(t) for t in (0, 0, 0, 500, 500)] == [0, 1, 2, 500, 501]


def test_the_clock_catching_up_with_the_stamps_continues_from_them():
    stamps = IncreasingStamps()
    assert [stamps.stamp(t) for t in (7, 7, 7, 8, 20)] == [7, 8, 9, 10, 20]


def test_a_restarted_clock_starts_the_stamps_over_from_its_time():
    stamps = IncreasingStamps()
    assert [stamps.stamp(t) for t in (90, 90, 3, 3)] == [90, 91, 3, 4]
