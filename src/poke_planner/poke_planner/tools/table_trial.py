"""One trial of the table benchmark, as a worker runs it: a `TrialSpec` in, a `TableTrial` row out.

A trial is (planner, scenario, trial index) under a sweep's base seed, disturbance and
settings. Its seeds come from (base seed, scenario name, trial index) alone
(`trial_seeds`): the disturbance draws (the run's friction, mass and friction field, the
tracker noise) and the plan requests' seeds, so trial k meets the same object with every
planner and gives the same row on any worker of any machine, except for the wall-clock
columns (`WALL_CLOCK_COLUMNS`).

A worker process keeps its planners (one of each kind, built and prepared again when the
scenario or the settings change: the object models are built before the trial, as
planner_node does at start-up, and timed in `models_s`) and the estimator's simulator, and
runs one trial at a time: PyBullet worlds are not shared between threads, so a worker with
several threads runs its trials one after the other.
"""
from __future__ import annotations

import math
import sys
import threading
import time
import traceback
import zlib
from dataclasses import asdict, dataclass

import numpy as np

from poke_interfaces_py.scenario import Scenario
from poke_planner.execution.object_estimate import EstimatorSettings, ObjectEstimator
from poke_planner.planning import Planner, make_planner
from poke_planner.planning.settings import PlannerSettings
from poke_planner.tools.closed_loop import LoopConfig, LoopOutcome, TrialFailure, run_goal
from poke_sim_bridge.disturbance import disturbance_settings
from poke_sim_bridge.propagator import SimPropagator
from poke_sim_bridge.simulated_run import SimulatedRun


@dataclass(frozen=True)
class TrialSpec:
    """What a worker needs to run one trial; the scenario travels with it, so a worker needs
    no scenario files."""

    planner: str
    scenario: Scenario
    trial: int
    seed: int  # the sweep's base seed
    disturbance: str  # a key of poke_sim_bridge.disturbance.DISTURBANCES
    settings: str  # the sweep's --setting overrides, 'name=value;...', as written in the CSV
    config: LoopConfig


@dataclass(frozen=True)
class TableTrial:
    """One CSV row: the trial's key, then how its goal ended (`LoopOutcome`), then what the
    disturbance drew and how long the worker took to build the planner's models."""

    planner: str
    scenario: str
    trial: int
    seed: int
    disturbance: str
    settings: str
    budget_s: float
    succeeded: bool
    failure: str  # a TrialFailure value, '' for a success
    reason: str
    pokes: int
    replans: int
    plans: int
    task_time_s: float
    planning_s: float
    estimation_s: float
    execution_s: float
    goal_distance_m: float
    friction: float  # the run's drawn object friction (before the friction field)
    mass: float
    friction_estimate: float
    initial_planning_s: float  # the first plan request's wall time (NaN: none was made)
    # The friction estimate after executed poke k, and the mean friction the simulator gave
    # pokes 1..k (the draw times the friction field where the object rested: what one
    # friction can explain); NaN where the trial did not get that far or did not estimate.
    friction_after_1: float
    friction_after_2: float
    friction_after_3: float
    friction_met_1: float
    friction_met_2: float
    friction_met_3: float
    models_s: float  # the planner's models built before this trial (0: built for an earlier one)

    def friction_after(self, pokes: int) -> tuple[float, float]:
        """(estimate, mean friction met) after `pokes` executed pokes (1 to ESTIMATED_POKES)."""
        return getattr(self, f'friction_after_{pokes}'), getattr(self, f'friction_met_{pokes}')

    @property
    def key(self) -> tuple[str, str, int, int, str, str, float]:
        return (self.planner, self.scenario, self.trial, self.seed, self.disturbance,
                self.settings, self.budget_s)

    @property
    def failure_cause(self) -> TrialFailure | None:
        return TrialFailure(self.failure) if self.failure else None


ESTIMATED_POKES = 3
"""Pokes after which a row keeps the friction estimate (`friction_after_1` ...)."""

WALL_CLOCK_COLUMNS = ('task_time_s', 'planning_s', 'estimation_s', 'initial_planning_s',
                      'models_s')
"""The columns that depend on the machine and its load; the others follow from the seeds."""


def spec_key(spec: TrialSpec) -> tuple[str, str, int, int, str, str, float]:
    """The `TableTrial.key` of the row `spec` will give."""
    return (spec.planner, spec.scenario.name, spec.trial, spec.seed, spec.disturbance,
            spec.settings, spec.config.planning_budget_s)


def trial_seeds(base_seed: int, scenario: str, trial: int) -> tuple[int, int]:
    """(disturbance seed, search seed) of trial `trial` of `scenario`: the same for every
    planner and on every machine (crc32, unlike hash(), is not salted per process)."""
    state = np.random.SeedSequence([base_seed, zlib.crc32(scenario.encode()), trial])
    disturbance, search = (int(value) % 2**31 for value in state.generate_state(2))
    return disturbance, search


_lock = threading.Lock()
_planners: dict[tuple[str, Scenario, PlannerSettings], Planner] = {}
_estimators: dict[tuple[Scenario, EstimatorSettings], tuple[ObjectEstimator, SimPropagator]] = {}


def run_trial(spec: TrialSpec) -> TableTrial:
    """Run one trial on this worker; a trial that raises is an ERROR row with its exception."""
    with _lock:
        try:
            return _run(spec)
        except Exception as exc:  # the sweep goes on; the CSV says what went wrong
            traceback.print_exc(file=sys.stderr)
            return error_row(spec, repr(exc))


def _run(spec: TrialSpec) -> TableTrial:
    planner, models_s = _planner(spec)
    estimator = _estimator(spec.scenario, spec.config.estimation)
    if estimator is None:  # the nominal object, whatever an earlier trial planned for
        nominal = spec.scenario.object
        planner.set_object_dynamics(nominal.friction, nominal.mass)
    disturbance_seed, search_seed = trial_seeds(spec.seed, spec.scenario.name, spec.trial)
    disturbance = disturbance_settings(spec.disturbance, disturbance_seed)
    with SimulatedRun(spec.scenario, disturbance) as run:
        outcome = run_goal(planner, run, spec.scenario.goal, spec.config, estimator,
                           search_seed)
        return _row(spec, outcome, run.object.friction, run.object.mass, models_s)


def _planner(spec: TrialSpec) -> tuple[Planner, float]:
    """This worker's planner for the spec, and the seconds its models took if built now."""
    key = (spec.planner, spec.scenario, spec.config.planner)
    if key in _planners:
        return _planners[key], 0.0
    for old in [k for k in _planners if k[0] == spec.planner]:
        # One planner of a kind at a time, or a long sweep keeps every world it ever built.
        # A sweep goes trial index by trial index over the scenarios, so every trial builds
        # its planner and pays for its goal's maps in its first plan, as a goal sent to
        # planner_node does.
        _planners.pop(old).close()
    planner = make_planner(spec.planner, spec.scenario, SimPropagator, spec.config.planner)
    started = time.perf_counter()
    planner.prepare()
    _planners[key] = planner
    return planner, time.perf_counter() - started


def _estimator(scenario: Scenario, settings: EstimatorSettings | None) -> ObjectEstimator | None:
    """This worker's estimator of the scenario's object (None if the loop does not estimate):
    a simulator of the nominal object that re-simulates executed pokes."""
    if settings is None:
        return None
    key = (scenario, settings)
    if key not in _estimators:
        for old in list(_estimators):
            _estimators.pop(old)[1].close()
        propagator = SimPropagator(scenario)
        _estimators[key] = (ObjectEstimator(scenario.object.friction, scenario.object.mass,
                                            propagator, settings), propagator)
    return _estimators[key][0]


def error_row(spec: TrialSpec, reason: str) -> TableTrial:
    """The row of a trial that raised, or whose worker died, instead of answering."""
    nan = float('nan')
    return _row(spec, LoopOutcome(False, TrialFailure.ERROR, reason, 0, 0, 0, nan, nan, nan,
                                  nan, nan, nan), nan, nan, 0.0)


def _row(spec: TrialSpec, outcome: LoopOutcome, friction: float, mass: float,
         models_s: float) -> TableTrial:
    columns = asdict(outcome)
    columns['failure'] = '' if outcome.failure is None else outcome.failure.value
    estimates, met = columns.pop('friction_after'), columns.pop('frictions_met')
    for k in range(1, ESTIMATED_POKES + 1):
        columns[f'friction_after_{k}'] = estimates[k - 1] if len(estimates) >= k else math.nan
        columns[f'friction_met_{k}'] = float(np.mean(met[:k])) if len(met) >= k else math.nan
    return TableTrial(planner=spec.planner, scenario=spec.scenario.name, trial=spec.trial,
                      seed=spec.seed, disturbance=spec.disturbance, settings=spec.settings,
                      budget_s=spec.config.planning_budget_s, friction=friction, mass=mass,
                      models_s=models_s, **columns)
