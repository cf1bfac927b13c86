"""Candidate pokes evaluated in batches, on worker processes that each hold a forward model.

A planner's iteration asks the forward model about a dozen candidate pokes at once (their
fastest feasible speeds, then their outcomes), and each answer is independent of the others:
`Rollouts` splits such a batch into one contiguous chunk per worker, so both cores simulate
while one plan runs. Results come back in the order asked, so the search is the same whatever
the number of workers. With one worker everything runs in this process (no pickling, no
start-up cost), which is what the tests and the multi-process benchmark use.

Workers are spawned (never forked: the planner node plans on a thread beside the ROS
executor); each builds its two propagators (the scene's and the bare table's) once, at
start-up, and ends itself once the planning process is gone (after a SIGKILL: measured gone
within 5.5 s).
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor

from poke_interfaces_py.domain import Action, PlanarPose
from poke_interfaces_py.outcome import Infeasibility, PokeOutcome
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.propagator import Propagator, PropagatorFactory

PARENT_CHECK_S = 1.0  # how often a worker checks that the planning process still exists

Pair = tuple[PlanarPose, Action]
"""A poke (a push, or a pick-and-place) and the resting pose it starts from."""

_worker_models: list[Propagator] = []  # in a worker process: the scene's, the bare table's


def _start_worker(propagators: PropagatorFactory, scenarios: Sequence[Scenario]) -> None:
    # Ctrl-C reaches the whole process group: the planning process decides what it means
    # and shuts the pool down; a worker interrupted mid-poke would only print a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _worker_models.extend(propagators(scenario) for scenario in scenarios)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()


def _exit_with_parent(parent: int) -> None:
    """End this worker once the planning process is gone (killed, so it never shut the pool
    down): a worker waiting for work would otherwise outlive it."""
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_S)
    os._exit(0)


Dynamics = tuple[float, float]
"""The object's friction and mass."""


def _worker_model(table: int, dynamics: Dynamics) -> Propagator:
    model = _worker_models[table]
    model.set_object_dynamics(*dynamics)
    return model


def _max_speeds(table: int, dynamics: Dynamics,
                pairs: Sequence[Pair]) -> list[float | Infeasibility]:
    model = _worker_model(table, dynamics)
    return [model.max_speed(start, action) for start, action in pairs]


def _outcomes(table: int, dynamics: Dynamics, pairs: Sequence[Pair]) -> list[PokeOutcome]:
    model = _worker_model(table, dynamics)
    return [model.propagate(start, action) for start, action in pairs]


def _outcomes_under(table: int, pair: Pair, samples: Sequence[Dynamics]) -> list[PokeOutcome]:
    return [_worker_model(table, dynamics).propagate(*pair) for dynamics in samples]


class Rollouts:
    """Batches of pokes answered by `workers` processes (or this one), on the scenario or, with
    `bare=True`, on its table without obstacles (where the poke models are built)."""

    def __init__(self, propagators: PropagatorFactory, scenario: Scenario,
                 workers: int = 1) -> None:
        self.workers = workers
        self._propagators, self._scenarios = propagators, (scenario, scenario.bare())
        self._local: dict[int, Propagator] = {}  # built on first use
        self.dynamics: Dynamics = (scenario.object.friction, scenario.object.mass)
        self._pool: ProcessPoolExecutor | None = None
        self._starting: list[Future] = []
        if workers > 1:
            self._pool = ProcessPoolExecutor(workers, multiprocessing.get_context('spawn'),
                                             _start_worker, (propagators, self._scenarios))
            # start every worker now, in the background
            self._starting = [self._pool.submit(_max_speeds, 0, self.dynamics, ())
                              for _ in range(workers)]

    def wait_ready(self) -> None:
        """Return once every worker holds its worlds (at once with one worker), so that the
        first batch does not pay for their start-up."""
        for future in self._starting:
            future.result()
        self._starting = []

    def set_object_dynamics(self, friction: float, mass: float) -> None:
        """Simulate the object with this friction and mass from the next batch on (workers
        receive it with every batch, so none keeps an older one)."""
        self.dynamics = (friction, mass)
        for model in self._local.values():
            model.set_object_dynamics(friction, mass)

    def max_speeds(self, pairs: Sequence[Pair], bare: bool = False) -> list[float | Infeasibility]:
        """The fastest feasible strike speed of each poke, or why it has none."""
        table = int(bare)
        if self._pool is None:
            return [self._model(table).max_speed(start, action) for start, action in pairs]
        return self._map(_max_speeds, table, pairs)

    def outcomes(self, pairs: Sequence[Pair], bare: bool = False) -> Iterator[PokeOutcome]:
        """Where each poke leaves the object, and what went wrong: simulated one by one as
        the caller reads them in this process (a caller that stops early saves the rest), all
        at once on workers."""
        table = int(bare)
        if self._pool is None:
            return (self._model(table).propagate(start, action) for start, action in pairs)
        return iter(self._map(_outcomes, table, pairs))

    def outcomes_under(self, start: PlanarPose, action: Action,
                       samples: Sequence[Dynamics]) -> list[PokeOutcome]:
        """The outcome of one poke under each of several object dynamics (robustness checks),
        split over the workers like a batch."""
        if self._pool is None:
            model = self._model(0)
            outcomes = []
            for dynamics in samples:
                model.set_object_dynamics(*dynamics)
                outcomes.append(model.propagate(start, action))
            model.set_object_dynamics(*self.dynamics)
            return outcomes
        size = -(-len(samples) // self.workers)
        futures = [self._pool.submit(_outcomes_under, 0, (start, action), samples[i:i + size])
                   for i in range(0, len(samples), size)]
        return [outcome for future in futures for outcome in future.result()]

    def _model(self, table: int) -> Propagator:
        if table not in self._local:
            self._local[table] = self._propagators(self._scenarios[table])
            self._local[table].set_object_dynamics(*self.dynamics)
        return self._local[table]

    def _map(self, function: Callable[[int, Dynamics, Sequence[Pair]], list], table: int,
             pairs: Sequence[Pair]) -> list:
        if not pairs:
            return []
        size = -(-len(pairs) // self.workers)  # ceiling: at most one chunk per worker
        chunks = [pairs[i:i + size] for i in range(0, len(pairs), size)]
        futures = [self._pool.submit(function, table, self.dynamics, chunk) for chunk in chunks]
        return [result for future in futures for result in future.result()]

    def close(self) -> None:
        """Release the propagators (and stop the workers)."""
        for model in self._local.values():
            model.close()
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
