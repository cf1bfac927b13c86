"""Table benchmark: the paper's Table I and II, each trial a closed loop without ROS.

    make bench-table TRIALS=20 SCENARIOS=s1,s2,s3,random:20 PLANNERS=pokerrt,low_impulse_pokerrt
    python -m poke_planner.tools.table_benchmark --trials 250 --scenarios s1,s2,s3,s4,s5,s6 \\
        --planners pokerrt,pokerrt_star [--workers 2 | --scheduler tcp://HOST:8786]

A trial (planner, scenario, trial index) plans, pokes the simulator under the disturbance
model and replans by the executor's policy (`closed_loop`), with every seed derived from the
base seed, the scenario and the trial index (`table_trial.trial_seeds`). Task time =
planning and replanning wall time + the estimator's updates + simulated execution time (the
arm's moves and the slide, at real-time pace). A trial fails if its plans take more than the
planning budget (240 s, the paper's) or a strike loses the object (off the table); the CSV
records the cause. The loop runs as the stack is configured: planner.yaml's settings (with
rollout_workers 1: the trials use the cores) and executor.yaml's policy and estimator,
`--setting NAME=VALUE` overriding a planner setting, or an executor value of
`EXECUTOR_SETTINGS`, for the whole sweep: `--setting estimate_object=false --setting
last_poke_margin_m=0 --setting robust_samples=0` is the nominal closed loop of the stack
benchmark, without ROS.
`random:COUNT[:SEED]` stands for generated scenarios (`tools.random_scenarios`, tables
nobody tuned for; written beside the CSV), `--random-trials` trials each (1 unless given),
pooled in one column of the tables, "generated (COUNT)".

Trials run on Dask distributed: a LocalCluster of `--workers` processes on this machine, or
`--scheduler ADDRESS` sends the same sweep to a running Dask scheduler (its workers need this
workspace's environment: the venv and `source install/setup.bash`; scenarios and settings
travel with each trial). Each trial is appended to the CSV as it finishes, and a rerun with
the same CSV skips the trials it holds (`--fresh` starts over). It prints Table I (task time
mean (stddev) and success, ours beside the paper's), success per scenario, Table II
(executed pokes) and the failures by cause, and draws the figures into `--figures`.
"""
from __future__ import annotations

import argparse
import logging
import math
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import yaml
from distributed import Client, LocalCluster, as_completed
from tqdm import tqdm

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.settings import SettingError, SettingSpec, setting_specs
from poke_planner.execution.object_estimate import EstimatorSettings
from poke_planner.execution.policy import ExecutionPolicy
from poke_planner.planning import planner_names
from poke_planner.planning.settings import PlannerSettings
from poke_planner.tools.closed_loop import PAPER_PLANNING_BUDGET_S, LoopConfig
from poke_planner.tools.launcher import EXECUTOR, PLANNER, params_file
from poke_planner.tools import random_scenarios
from poke_planner.tools.planner_benchmark import parse_settings, planner_settings
from poke_planner.tools.table_figures import save_figures
from poke_planner.tools.table_report import (
    Cells, estimation_table, failure_lines, initial_planning_table, paper_pattern, success_table,
    summarize, table_one, table_two,
)
from poke_planner.tools.table_trial import (
    TableTrial, TrialSpec, error_row, run_trial, spec_key,
)
from poke_planner.tools.trial_csv import TrialWriter, read_trials
from poke_sim_bridge.disturbance import DISTURBANCES


def node_parameters(node: str, file: str) -> dict[str, object]:
    """The ros__parameters of `node` in poke_planner's config/<file>.yaml."""
    return yaml.safe_load(params_file('poke_planner', file).read_text())[node]['ros__parameters']


def estimator_settings(values: dict[str, object]) -> EstimatorSettings:
    """The estimator's settings from executor.yaml's `estimation` values."""
    return EstimatorSettings(**{spec.name: spec.check(values[spec.name])
                                for spec in setting_specs(EstimatorSettings)
                                if spec.name in values})


EXECUTOR_SETTINGS = ('replan_position_m', 'replan_yaw_deg', 'max_replans', 'last_poke_margin_m',
                     'estimate_object', 'model_step')
"""executor.yaml's values the loop uses, which `--setting` may override like a planner's:
`estimate_object=false;last_poke_margin_m=0;robust_samples=0` is the stack benchmark's
`nominal` configuration."""


def loop_config(budget_s: float, overrides: str) -> LoopConfig:
    """The closed loop as the stack is configured (planner.yaml, executor.yaml), one rollout
    worker per planner, the planning budget and the 'name=value;...' overrides (YAML values)
    of planner settings and of `EXECUTOR_SETTINGS`."""
    planner = node_parameters(PLANNER, 'planner')
    executor = node_parameters(EXECUTOR, 'executor')
    values = parse_settings(overrides)
    for name in EXECUTOR_SETTINGS:
        if name in values:
            executor[name] = SettingSpec(name, executor[name], '').check(values.pop(name))
    names = {spec.name for spec in setting_specs(PlannerSettings)}
    defaults = {name: value for name, value in planner.items() if name in names}
    settings = planner_settings(budget_s, values, {**defaults, 'rollout_workers': 1})
    policy = ExecutionPolicy(float(executor['replan_position_m']),
                             math.radians(float(executor['replan_yaw_deg'])),
                             int(executor['max_replans']),
                             float(executor['last_poke_margin_m']))
    estimation = estimator_settings(executor['estimation']) \
        if executor['estimate_object'] else None
    return LoopConfig(settings, policy, estimation, float(executor['model_step']), budget_s)


@contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator[Client]:
    """A client of the scheduler at `scheduler`, else of a LocalCluster of `workers`
    single-threaded processes (one trial at a time each) that ends with the sweep."""
    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    # No memory limit: a worker's planners hold worlds and models of hundreds of MB, which
    # Dask's default share of the RAM would answer by pausing or restarting the worker.
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      memory_limit=0, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def sweep_order(planners: Sequence[str], scenarios: Sequence[Scenario],
                trials: dict[str, int]) -> list[tuple[str, Scenario, int]]:
    """Every (planner, scenario, trial index) of a sweep, `trials[name]` per scenario, trial
    index first: a sweep stopped part way (a day's sweep on one machine is run in parts, each
    resuming from the CSV) leaves every cell with the same number of trials, give or take
    one, instead of some cells complete and others empty."""
    return [(planner, scenario, trial)
            for trial in range(max(trials.values(), default=0))
            for scenario in scenarios if trial < trials[scenario.name]
            for planner in planners]


def run_sweep(client: Client, specs: Sequence[TrialSpec], writer: TrialWriter[TableTrial],
              trials: list[TableTrial]) -> None:
    """Run `specs` on the client's workers, appending each row to `trials` and the CSV as it
    finishes, with a progress bar and ETA on stderr. A trial whose worker died (Dask gives
    up after it has killed a few) is an ERROR row; Ctrl-C cancels what is left."""
    futures = {client.submit(run_trial, spec, pure=False): spec for spec in specs}
    try:
        with tqdm(total=len(specs), unit='trial', file=sys.stderr, smoothing=0.1) as bar:
            for future in as_completed(futures):
                try:
                    trial: TableTrial = future.result()
                except Exception as exc:  # KilledWorker, or a spec that cannot be unpickled
                    trial = error_row(futures[future], repr(exc))
                trials.append(trial)
                writer.write(trial)
                bar.set_postfix_str(f'{trial.planner} {trial.scenario} #{trial.trial}: '
                                    + ('ok' if trial.succeeded else trial.failure))
                bar.update()
    finally:
        client.cancel(list(futures))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=20, help='trials per planner and scenario')
    parser.add_argument('--scenarios', default='s1,s2,s3,s4,s5,s6',
                        help='scenario names, files and random:COUNT[:SEED], comma-separated')
    parser.add_argument('--random-trials', type=int, default=1,
                        help='trials per generated scenario (default: 1)')
    parser.add_argument('--planners', default=','.join(planner_names()),
                        help=f"comma-separated, of {', '.join(planner_names())} (default: all)")
    parser.add_argument('--workers', type=int, default=2,
                        help='worker processes of the local cluster (without --scheduler)')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help='run on the Dask scheduler at ADDRESS instead of a local cluster')
    parser.add_argument('--seed', type=int, default=0, help='base seed of every trial')
    parser.add_argument('--disturbance', choices=sorted(DISTURBANCES), default='full')
    parser.add_argument('--budget', type=float, default=PAPER_PLANNING_BUDGET_S,
                        help='planning budget of one trial (s), all its plans together')
    parser.add_argument('--setting', action='append', default=[], metavar='NAME=VALUE',
                        help='a PlannerSettings value for every planner, or one of '
                             f"executor.yaml's {', '.join(EXECUTOR_SETTINGS)} (repeatable)")
    parser.add_argument('--csv', type=Path, default=Path('bench_results/table.csv'))
    parser.add_argument('--fresh', action='store_true',
                        help='start over instead of resuming from the CSV')
    parser.add_argument('--figures', default='docs/benchmarks',
                        help="directory of the PNG figures ('' for none)")
    args = parser.parse_args(argv)
    planners = args.planners.split(',')
    unknown = sorted(set(planners) - set(planner_names()))
    if unknown:
        parser.error(f"unknown planners: {', '.join(unknown)}")
    settings = ';'.join(args.setting)
    try:
        config = loop_config(args.budget, settings)
        names = args.scenarios.split(',')
        paths = random_scenarios.expand(names, args.csv.parent / 'scenarios')
        scenarios = [load_scenario(path) for path in paths]
    except (ScenarioError, SettingError, FileNotFoundError) as exc:
        parser.error(str(exc))
    generated = [s.name for path, s in zip(paths, scenarios) if path not in names]
    columns = {name: f'generated ({len(generated)})' for name in generated}
    counts = {s.name: args.random_trials if s.name in columns else args.trials
              for s in scenarios}
    specs = [TrialSpec(planner, scenario, trial, args.seed, args.disturbance, settings, config)
             for planner, scenario, trial in sweep_order(planners, scenarios, counts)]
    if args.fresh and args.csv.exists():
        args.csv.unlink()
    try:
        done = read_trials(args.csv, TableTrial)
    except ValueError as exc:
        parser.error(str(exc))
    wanted = {spec_key(spec) for spec in specs}
    trials = [t for t in done if t.key in wanted]
    have = {t.key for t in trials}
    todo = [spec for spec in specs if spec_key(spec) not in have]
    where = f'scheduler {args.scheduler}' if args.scheduler else f'{args.workers} local workers'
    print(f'{len(specs)} trials, {len(trials)} already in {args.csv}, {len(todo)} to run on '
          f'{where}', file=sys.stderr, flush=True)
    interrupted = False
    with TrialWriter(args.csv, TableTrial) as writer:
        try:
            if todo:
                with dask_client(args.scheduler, args.workers) as client:
                    run_sweep(client, todo, writer, trials)
        except KeyboardInterrupt:
            interrupted = True
    shown = list(dict.fromkeys(columns.get(s.name, s.name) for s in scenarios))
    cells = summarize(trials, columns)
    print(report(cells, planners, shown, args, interrupted,
                 estimation_table(trials, planners)))
    if args.figures and trials:
        subtitle = _subtitle(args) + (
            f' (interrupted: {len(trials)} of {len(specs)} trials)' if interrupted else '')
        figures = save_figures(cells, planners, shown, Path(args.figures), subtitle)
        print(f"\nFigures: {', '.join(map(str, figures))}")
    return 1 if interrupted else 0


def _subtitle(args: argparse.Namespace) -> str:
    generated = f' ({args.random_trials} per generated scenario)' \
        if random_scenarios.PREFIX in args.scenarios else ''
    return (f'{args.trials} closed-loop trials per cell{generated}, '
            f'disturbance {args.disturbance}, '
            f'seed {args.seed}, planning budget {args.budget:g} s')


def report(cells: Cells, planners: list[str], scenarios: list[str],
           args: argparse.Namespace, interrupted: bool, estimation: str | None = None) -> str:
    """The Markdown the sweep prints: its tables and failures, by planner and column, and
    the `estimation` table if the loop estimated the object."""
    failures = failure_lines(cells, planners, scenarios) or ['- none']
    learnt = [] if estimation is None else \
        ['\nFriction estimate, relative error after executed pokes:\n', estimation]
    extra = f', settings {";".join(args.setting)}' if args.setting else ''
    return '\n'.join([
        f'\n## Table benchmark: {_subtitle(args)}{extra}'
        + (' (interrupted: the trials done so far)' if interrupted else '') + '\n',
        'Table I: task time (s), mean (stddev) over the successful trials, and success:\n',
        table_one(cells, planners, scenarios),
        '\nSuccess per scenario:\n', success_table(cells, planners, scenarios),
        "\nThe paper's pattern, checked on these trials:\n",
        *([check.line() for check in paper_pattern(cells)]
          or ['- none of its planners ran in S1-S6']),
        '\nTable II: executed pokes, mean (stddev) over the successful trials:\n',
        table_two(cells, planners, scenarios),
        '\nFailures by cause:\n', *failures,
        '\nFirst plan request, median wall time (s):\n',
        initial_planning_table(cells, planners, scenarios), *learnt,
        f'\nTask time = planning + replanning wall time + estimation + simulated execution '
        f'(real-time pace). Paper: SPEC §8, 250 trials per cell. CSV: {args.csv}'])


if __name__ == '__main__':
    sys.exit(main())
