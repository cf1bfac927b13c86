"""The sim bridge's simulated timeline: wall pace when idle, physics time during strikes."""
import pytest

from poke_sim_bridge.sim_clock import NS_PER_S, SimClock, Ticker

pytestmark = pytest.mark.unit

STEP_S = 1.0 / 240.0
MS = 1_000_000


class FakeWall:
    """A steady clock the test moves by hand (ns)."""

    def __init__(self) -> None:
        self.ns = 5_000 * NS_PER_S  # any origin: the simulated timeline starts at 0 anyway

    def __call__(self) -> int:
        return self.ns


@pytest.fixture
def wall() -> FakeWall:
    return FakeWall()


def test_idle_time_starts_at_zero_and_follows_the_wall(wall):
    clock = SimClock(wall)
    assert clock.now_ns() == 0
    wall.ns += 250 * MS
    assert clock.now_ns() == 250 * MS


def test_a_strike_advances_by_its_simulated_time_however_little_wall_time_passes(wall):
    clock = SimClock(wall)
    wall.ns += 1 * NS_PER_S
    steps = 537  # a 2.2 s strike, computed in 70 ms
    for k in range(1, steps + 1):
        clock.physics_step(k * STEP_S)
        wall.ns += 70 * MS // steps
    assert clock.now_ns() == NS_PER_S + round(steps * STEP_S * NS_PER_S)


def test_after_a_strike_the_clock_follows_the_wall_from_where_the_physics_left_it(wall):
    clock = SimClock(wall)
    clock.physics_step(2.0)
    wall.ns += 100 * MS
    clock.physics_ended()
    assert clock.now_ns() == 2 * NS_PER_S
    wall.ns += 300 * MS
    assert clock.now_ns() == 2 * NS_PER_S + 300 * MS


def test_the_clock_never_goes_back(wall):
    clock = SimClock(wall)
    readings = []
    for strike in range(3):
        wall.ns += 40 * MS
        readings.append(clock.now_ns())
        for elapsed in (STEP_S, 2 * STEP_S, STEP_S):  # a hook that repeats an earlier time
            clock.physics_step(elapsed)
            readings.append(clock.now_ns())
        clock.physics_ended()
        readings.append(clock.now_ns())
    assert readings == sorted(readings)
    assert readings[-1] == 3 * (40 * MS + round(2 * STEP_S * NS_PER_S))


def test_a_strike_without_physics_leaves_the_wall_pace(wall):
    clock = SimClock(wall)
    wall.ns += 10 * MS
    clock.physics_ended()  # refused before its first step
    wall.ns += 10 * MS
    assert clock.now_ns() == 20 * MS


def test_a_ticker_asked_at_every_physics_step_is_due_at_its_rate_on_average():
    ticker = Ticker(20 * MS)  # 50 Hz
    due = [k for k in range(240) if ticker.due(round(k * STEP_S * NS_PER_S))]
    assert len(due) == 50
    gaps = {b - a for a, b in zip(due, due[1:])}
    assert gaps <= {4, 5}  # 20 ms is 4.8 steps


def test_a_ticker_is_due_once_per_grid_cell_however_often_it_is_asked():
    ticker = Ticker(10 * MS)
    assert [ticker.due(t * MS) for t in (0, 3, 9, 10, 19, 31, 32, 40)] == \
        [True, False, False, True, False, True, False, True]
