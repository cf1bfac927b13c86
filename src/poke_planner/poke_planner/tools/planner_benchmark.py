"""Planner benchmark: every planner x scenario, N seeded trials from the scenario's start.

    make bench-planner TRIALS=20 SCENARIOS=s1,s3,random:50 PLANNERS=pokerrt,informed_pokerrt
    python -m poke_planner.tools.planner_benchmark --trials 20 --scenarios s1,random:50:7

`--planners` takes the registry's names; OMPL's (ompl_rrt, ompl_kpiece1, ompl_est) need the
optional extra of requirements-ompl.txt, which `make bench-planner` installs. A name that is
unknown or cannot be built here stops the sweep before it starts, saying why.

Trials run on worker processes (both cores by default; `--workers 1` runs them in this
process, where a planner may start rollout workers of its own). A trial's planning time is
the request's: each planner builds its object models first (`Planner.prepare`: informed PokeRRT's
data set and strike speed map), as planner_node does before it offers its service, and that
time is its own column ("models s", the median over the planners that built them). `random:COUNT[:SEED]` stands for the
generated scenarios of `tools.random_scenarios` (tables nobody tuned for), which get
`--random-trials` trials each (1 unless given). A success counts only if the plan, replayed
from the start in a fresh world, ends in the goal region (`plan_check.replay_plan`).

The sweep survives: a trial that raises is recorded as ERROR with its exception and the
others go on; every trial is appended to the CSV as it finishes, so Ctrl-C keeps what is
done, and a rerun with the same CSV skips the trials it already holds (`--fresh` starts
over). It prints a Markdown table with the paper's numbers beside ours, and the generated
scenarios that no planner solved.
"""
from __future__ import annotations

import argparse
import multiprocessing
import statistics
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.settings import SettingError, setting_specs
from poke_planner.planning import Planner, check_planner, make_planner
from poke_planner.planning.plan_check import replay_plan
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.settings import PlannerSettings
from poke_planner.tools import random_scenarios
from poke_planner.tools.trial_csv import TrialWriter, read_trials
from poke_sim_bridge.propagator import SimPropagator

PaperRow = tuple[float | None, ...]
"""One value per scenario S1..S6; None where the planner cannot do the task (the paper's N/A)."""

# SPEC §8: mean task time (s) and mean pokes of the published results, per scenario. The
# low-impulse rows are the journal's (the workshop paper's source keeps them commented out).
PAPER_TASK_TIME: dict[str, PaperRow] = {
    'pokerrt': (49.69, 196.54, 167.55, 64.14, 116.35, 171.77),
    'pokerrt_star': (46.43, 212.74, 232.42, 70.47, 132.62, 130.01),
    'low_impulse_pokerrt': (123.71, 328.66, 322.28, 135.80, None, None),
    'low_impulse_pokerrt_star': (169.87, 378.90, 346.70, 165.91, None, None),
    'pick_and_place': (16.29, 17.71, 16.14, None, 19.15, None),
    'push': (122.68, 284.78, 249.32, 117.58, None, None),  # the Two-Level Push Planner
}
PAPER_POKES: dict[str, PaperRow] = {
    'pokerrt': (6.10, 8.21, 7.94, 6.77, 4.56, 8.17),
    'pokerrt_star': (3.93, 4.62, 4.49, 4.76, 3.71, 3.65),
    'push': (8.72, 8.61, 7.68, 8.53, None, None),
}
# Table I's spreads: standard deviation of the task time per scenario, and the success rate
# averaged over S1-S6 with its standard deviation across the scenarios.
PAPER_TASK_TIME_STD: dict[str, PaperRow] = {
    'pokerrt': (21.11, 124.61, 138.63, 52.45, 89.72, 103.21),
    'pokerrt_star': (21.67, 100.01, 118.63, 38.82, 98.27, 84.05),
    'low_impulse_pokerrt': (36.72, 107.18, 138.05, 32.91, None, None),
    'low_impulse_pokerrt_star': (71.28, 122.21, 111.71, 44.87, None, None),
    'pick_and_place': (3.76, 3.81, 3.25, None, 4.99, None),
    'push': (47.07, 104.40, 68.30, 67.05, None, None),
}
PAPER_SUCCESS: dict[str, tuple[float, float]] = {
    'pokerrt': (0.88, 0.31),
    'pokerrt_star': (0.87, 0.31),
    'low_impulse_pokerrt': (0.63, 0.18),
    'low_impulse_pokerrt_star': (0.53, 0.28),
    'pick_and_place': (0.67, 0.00),
    'push': (0.44, 0.26),
}
# The informed planner is set beside the paper's PokeRRT*, the planner it improves on.
for _table in (PAPER_TASK_TIME, PAPER_TASK_TIME_STD, PAPER_SUCCESS, PAPER_POKES):
    _table['informed_pokerrt'] = _table['pokerrt_star']
ERROR = 'ERROR'
"""`Trial.status` of a trial that raised instead of answering."""


@dataclass(frozen=True)
class Trial:
    planner: str
    scenario: str
    seed: int
    status: str
    verified: bool
    reason: str
    planning_time_s: float
    pokes: int
    nodes: int
    simulated_pokes: int
    budget_s: float = 0.0
    settings: str = ''  # the --setting overrides, 'name=value;...'
    models_s: float = 0.0  # building the planner's object models before this trial (0: reused)

    @property
    def key(self) -> tuple[str, str, int, float, str]:
        return (self.planner, self.scenario, self.seed, self.budget_s, self.settings)


_planners: dict[tuple[str, str, float, str], Planner] = {}


Job = tuple[str, str, int, float, str]
"""(planner, scenario name or path, seed, budget in s, settings 'name=value;...')."""


def run_trial(job: Job) -> Trial:
    """One seeded problem (in a worker process, reusing that worker's planners); a trial that
    raises is returned as ERROR with its exception instead."""
    planner_name, scenario_path, seed, budget, settings = job
    try:
        return _solve(planner_name, scenario_path, seed, budget, settings)
    except Exception as exc:  # the sweep goes on; the CSV says what went wrong
        traceback.print_exc(file=sys.stderr)
        return Trial(planner_name, _name(scenario_path), seed, ERROR, False, repr(exc), 0.0, 0,
                     0, 0, budget, settings)


def _name(scenario_path: str) -> str:
    return Path(scenario_path).stem if scenario_path.endswith('.yaml') else scenario_path


def parse_settings(settings: str) -> dict[str, object]:
    """A sweep's 'name=value;...' overrides (as `--setting` gives them) by name, YAML values."""
    pairs = (item.partition('=') for item in filter(None, settings.split(';')))
    return {name: yaml.safe_load(text) for name, _, text in pairs}


def planner_settings(budget: float, overrides: dict[str, object],
                     defaults: dict[str, object] | None = None) -> PlannerSettings:
    """PlannerSettings with the time budget and the `overrides` (values by setting name), on
    top of `defaults` (the same; PlannerSettings' own for the rest)."""
    values: dict[str, object] = {**(defaults or {}), 'time_budget_s': budget, **overrides}
    specs = {spec.name: spec for spec in setting_specs(PlannerSettings)}
    unknown = sorted(set(values) - set(specs))
    if unknown:
        raise SettingError(f"unknown planner settings: {', '.join(unknown)}")
    return PlannerSettings(**{name: specs[name].check(v) for name, v in values.items()})


def _solve(planner_name: str, scenario_path: str, seed: int, budget: float,
           settings: str) -> Trial:
    key = (planner_name, scenario_path, budget, settings)
    models_s = 0.0
    if key not in _planners:
        for old in [k for k in _planners if k[0] == planner_name]:
            # Trials come scenario by scenario: one planner of a kind at a time, or a sweep
            # over many scenarios keeps every world (and rollout worker) it ever built.
            _planners.pop(old).close()
        scenario = load_scenario(scenario_path)
        planner = make_planner(planner_name, scenario, SimPropagator,
                               planner_settings(budget, parse_settings(settings)))
        started = time.perf_counter()
        planner.prepare()  # as planner_node does before it offers the service
        models_s = time.perf_counter() - started
        _planners[key] = planner
    planner = _planners[key]
    problem = PlanningProblem.from_scenario(planner.scenario)
    result = planner.solve(problem, seed=seed)
    problem_text = result.reason
    verified = False
    if result.succeeded:
        with SimPropagator(planner.scenario) as fresh:
            failure = replay_plan(fresh, result.plan, problem.goal)
        verified = failure is None
        problem_text = failure or result.reason
    return Trial(planner_name, planner.scenario.name, seed, result.status.value, verified,
                 problem_text, result.stats.planning_time_s,
                 result.plan.num_pokes if result.plan else 0, result.stats.num_nodes,
                 result.stats.simulated_pokes, budget, settings, models_s)


def _scenario_index(scenario: str) -> int:
    """0..5 for the paper's scenarios 's1'..'s6' (and any 's<N>'), else -1."""
    return int(scenario[1:]) - 1 if scenario[:1] == 's' and scenario[1:].isdigit() else -1


def paper_number(values: dict[str, PaperRow], planner: str, scenario: str) -> float | None:
    """The paper's value for planner and scenario 's<N>' (None: N/A, or not in the paper)."""
    row, index = values.get(planner, ()), _scenario_index(scenario)
    return row[index] if 0 <= index < len(row) else None


def paper_value(values: dict[str, PaperRow], planner: str, scenario: str) -> str:
    """The paper's value for planner and scenario 's<N>' as text: 'N/A' where the paper has
    the planner fail the task, '-' where it has no number."""
    row, index = values.get(planner, ()), _scenario_index(scenario)
    if not 0 <= index < len(row):
        return '-'
    return 'N/A' if row[index] is None else f'{row[index]:.2f}'


def _row(planner: str, label: str, cell: list[Trial], paper: tuple[str, str]) -> str:
    good = [t for t in cell if t.verified]
    times = [t.planning_time_s for t in cell]
    built = [t.models_s for t in cell if t.models_s > 0.0]
    return (f'| {planner} | {label} | {len(good) / len(cell):.2f} ({len(good)}/{len(cell)}) | '
            f'{statistics.median(times):.2f} | {np.percentile(times, 90):.2f} | '
            + (f'{statistics.mean(t.pokes for t in good):.2f}' if good else '-') + ' | '
            + (f'{statistics.median(built):.2f}' if built else '-') + ' | '
            + f'{statistics.mean(t.nodes for t in cell):.0f} | '
            f'{statistics.mean(t.simulated_pokes for t in cell):.0f} | {paper[0]} | {paper[1]} |')


def summary_table(trials: list[Trial], planners: list[str], scenarios: list[str],
                  generated: set[str]) -> str:
    """Markdown: a row per planner and named scenario, one per planner for all the generated
    scenarios together."""
    lines = ['| planner | scenario | success | median plan s | p90 plan s | mean pokes | '
             'median models s | mean nodes | mean sim pokes | paper task s | paper pokes |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for planner in planners:
        for scenario in (s for s in scenarios if s not in generated):
            cell = [t for t in trials if t.planner == planner and t.scenario == scenario]
            if cell:
                lines.append(_row(planner, scenario, cell, (
                    paper_value(PAPER_TASK_TIME, planner, scenario),
                    paper_value(PAPER_POKES, planner, scenario))))
        cell = [t for t in trials if t.planner == planner and t.scenario in generated]
        if cell:
            label = f'generated ({len({t.scenario for t in cell})})'
            lines.append(_row(planner, label, cell, ('-', '-')))
    return '\n'.join(lines)


def unsolved(trials: list[Trial], generated: set[str]) -> list[str]:
    """The generated scenarios that no trial of any planner solved, with what each said."""
    lines = []
    for scenario in sorted(generated):
        cell = [t for t in trials if t.scenario == scenario]
        if cell and not any(t.verified for t in cell):
            said = '; '.join(f'{t.planner} {t.status} in {t.planning_time_s:.1f} s'
                             for t in cell)
            lines.append(f'- {scenario}: {said}')
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=20)
    parser.add_argument('--random-trials', type=int, default=1,
                        help='trials per generated scenario (default: 1)')
    parser.add_argument('--scenarios', default='s1,s2,s3,s4,s5,s6',
                        help='names, paths and random:COUNT[:SEED], comma-separated')
    parser.add_argument('--planners', default='pokerrt,informed_pokerrt')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--budget', type=float, default=240.0, help='time budget per plan (s)')
    parser.add_argument('--csv', type=Path, default=Path('bench_results/planner.csv'))
    parser.add_argument('--fresh', action='store_true',
                        help='start over instead of resuming from the CSV')
    parser.add_argument('--setting', action='append', default=[], metavar='NAME=VALUE',
                        help='a PlannerSettings value for every planner (repeatable)')
    args = parser.parse_args(argv)
    settings = ';'.join(args.setting)
    try:
        planner_settings(args.budget, parse_settings(settings))
    except (SettingError, ValueError) as exc:
        parser.error(str(exc))
    planners = args.planners.split(',')
    for planner in planners:
        try:
            check_planner(planner)
        except ValueError as exc:  # unknown, or an optional package it needs is missing
            parser.error(str(exc))
    names = args.scenarios.split(',')
    try:
        paths = random_scenarios.expand(names, args.csv.parent / 'scenarios')
        loaded = {path: load_scenario(path).name for path in paths}
    except ScenarioError as exc:
        parser.error(str(exc))
    generated = {loaded[p] for p in paths if p.endswith('.yaml') and p not in names}
    jobs = [(planner, path, seed, args.budget, settings) for planner in planners for path in paths
            for seed in range(args.random_trials if loaded[path] in generated else args.trials)]
    if args.fresh and args.csv.exists():
        args.csv.unlink()
    try:
        done = read_trials(args.csv, Trial)
    except ValueError as exc:
        parser.error(str(exc))
    have = {t.key for t in done}
    todo = [job for job in jobs if (job[0], loaded[job[1]], *job[2:]) not in have]
    wanted = {(job[0], loaded[job[1]], *job[2:]) for job in jobs}
    trials = [t for t in done if t.key in wanted]
    print(f'{len(jobs)} trials, {len(trials)} already in {args.csv}, {len(todo)} to run',
          file=sys.stderr, flush=True)
    interrupted = _run(todo, args.workers, args.csv, trials)
    trials.sort(key=lambda t: (t.planner, t.scenario, t.seed))
    print(f'\n## Planner benchmark: {args.trials} trials per named scenario, '
          f'{args.random_trials} per generated one, budget {args.budget:.0f} s, '
          f'{args.workers} workers' + (f', settings {settings}' if settings else '')
          + (' (interrupted: the trials done so far)' if interrupted else '') + '\n')
    print(summary_table(trials, planners, [loaded[p] for p in paths], generated))
    missed = unsolved(trials, generated)
    if missed:
        print(f'\nGenerated scenarios no planner solved within {args.budget:.0f} s:')
        print('\n'.join(missed))
    print(f'\nPaper columns: mean task time (planning + execution) and mean pokes, SPEC §8. '
          f'CSV: {args.csv}')
    return 1 if interrupted else 0


def _run(jobs: list[Job], workers: int, path: Path,
         trials: list[Trial]) -> bool:
    """Run `jobs`, appending each trial to `trials` and to the CSV at `path` as it finishes;
    True if Ctrl-C stopped the sweep."""
    # One worker runs the trials in this process, so that a planner may start its own
    # rollout workers (a pool's worker processes cannot have children).
    pool = multiprocessing.get_context('spawn').Pool(workers) if workers > 1 else None
    with TrialWriter(path, Trial) as writer:
        try:
            results = pool.imap_unordered(run_trial, jobs) if pool else map(run_trial, jobs)
            for count, trial in enumerate(results, start=1):
                trials.append(trial)
                writer.write(trial)
                outcome = (f'{trial.pokes} pokes' if trial.verified
                           else f'{trial.status}: {trial.reason}')
                print(f'[{count}/{len(jobs)}] {trial.planner} {trial.scenario} seed '
                      f'{trial.seed}: {outcome} in {trial.planning_time_s:.2f} s',
                      file=sys.stderr, flush=True)
        except KeyboardInterrupt:
            return True
        finally:
            if pool is not None:
                pool.terminate()
            else:  # this process's planners (and their rollout workers) end with the sweep
                for planner in _planners.values():
                    planner.close()
                _planners.clear()
    return False


if __name__ == '__main__':
    sys.exit(main())
