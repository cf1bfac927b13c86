"""Stack benchmark: N goals per scenario through the whole running stack, disturbed, for the
robust closed loop and the nominal one on the same disturbances.

    make bench-stack TRIALS=5 SCENARIOS=s1,s2,s3,s4,s5,s6
    python -m poke_planner.tools.stack_benchmark --trials 20 --scenarios s1,random:20 \\
        [--seed 0] [--configurations robust,nominal] [--disturbance full]

Per scenario and configuration it starts one stack (`stack_session.running_stack`, no
recorder) whose sim bridge runs as fast as possible (real_time_factor 0; `--real-time-factor
1` paces strikes like a real arm, for task times a lab would see) with its disturbance
seeded with `--seed`. Every trial resets the sim (/poke_sim/reset), which puts the object
back at the start and draws the next friction and mass from the seeded stream, so trial k
meets the same object in every configuration; then it sends the scenario's goal and waits
for the executor's terminal state.

Disturbance `full` (the default): per-run friction and mass (+-15 %), tracker noise, a
friction field over the table (+-10 % over 20 cm) and 50 ms of tracker latency; `basic`:
the per-run draws and the noise only. Configurations: `robust`, the stack as configured
(the executor estimates the object and replans before a last poke predicted to land near
the goal's edge, the planner checks its decisive pokes under robust_samples object
samples); `nominal`, the same stack planning for the nominal object without those checks
(estimate_object false, last_poke_margin_m 0, robust_samples 0). `random:COUNT[:SEED]` stands for generated
scenarios (`tools.random_scenarios`), which get one trial each unless `--random-trials`.

It prints progress, a Markdown table per configuration and scenario (success, task time,
pokes, replans, failures by cause), the friction estimate's error after 1, 2 and 3 pokes
against the run's drawn friction and against the friction the strikes met (`sim_friction`), and writes a CSV with one row per trial as it ends.
Ctrl-C or SIGTERM stops the sweep after cleaning up its stack and reports what it finished.
A rerun with the same disturbance, seed and real-time factor resumes from the CSV (`--fresh` starts over): it
runs only the trials the CSV lacks (or holds as ERROR), resetting the sim once for each one
it skips, so that every trial still meets its own object and friction field; the tracker
noise of a resumed trial is drawn afresh, since the noise the skipped trials used is not
replayed. The sweep of 20 goals per scenario and configuration takes hours: it can be run in
parts.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
from collections import Counter
from collections.abc import Callable, Container, Sequence
from dataclasses import asdict, dataclass, fields, make_dataclass
from pathlib import Path

import numpy as np

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.validation import ContractError
from poke_planner.tools import random_scenarios
from poke_planner.tools.launcher import EXECUTOR, PLANNER, SIM_BRIDGE
from poke_planner.tools.planner_benchmark import PAPER_POKES, PAPER_TASK_TIME, paper_value
from poke_planner.tools.stack_client import StackError
from poke_planner.tools.stack_session import (
    GoalOutcome, Overrides, interrupt_on_sigterm, run_goal, running_stack,
)
from poke_planner.tools.table_report import error_spread
from poke_planner.tools.trial_csv import TrialWriter, read_trials
from poke_sim_bridge.disturbance import (
    DISTURBANCES, DisturbanceSettings, disturbance_settings, run_frictions,
)

STACK_ERROR = 'ERROR'
"""`GoalOutcome.state` of a trial that could not run because the stack failed."""

CONFIGURATIONS: dict[str, Overrides] = {
    'robust': {},
    'nominal': {EXECUTOR: {'estimate_object': False, 'last_poke_margin_m': 0.0},
                PLANNER: {'robust_samples': 0}},
}
"""Parameter overrides of each configuration on top of the config/ files."""


@dataclass(frozen=True)
class Trial:
    configuration: str
    scenario: str
    trial: int
    outcome: GoalOutcome
    friction: float = math.nan  # the run's drawn object friction


@dataclass(frozen=True)
class Sweep:
    """What makes two runs parts of one sweep, so that a rerun may resume the other's CSV."""

    disturbance: str
    seed: int
    real_time_factor: float


_SEQUENCES = ('friction_after', 'strike_frictions')
"""GoalOutcome's per-poke fields: space-separated numbers in a CSV cell."""

StackRow = make_dataclass('StackRow', [
    ('configuration', 'str'), ('scenario', 'str'), ('trial', 'int'),
    *((f.name, f.type) for f in fields(Sweep)), ('friction', 'float'),
    *((f.name, 'str' if f.name in _SEQUENCES else f.type) for f in fields(GoalOutcome)),
    ('succeeded', 'bool')], frozen=True)
StackRow.__doc__ = """One trial as a row of the sweep's CSV (`trial_csv`): the trial, its Sweep,
the run's drawn friction and every GoalOutcome field."""


def to_row(trial: Trial, sweep: Sweep) -> StackRow:
    """`trial`'s CSV row in `sweep`."""
    outcome = asdict(trial.outcome)
    for name in _SEQUENCES:
        outcome[name] = ' '.join(repr(value) for value in outcome[name])
    return StackRow(trial.configuration, trial.scenario, trial.trial, **asdict(sweep),
                    friction=trial.friction, **outcome, succeeded=trial.outcome.succeeded)


def from_row(row: StackRow) -> Trial:
    """The trial a CSV row holds (the inverse of `to_row`)."""
    outcome = {f.name: getattr(row, f.name) for f in fields(GoalOutcome)}
    for name in _SEQUENCES:
        outcome[name] = tuple(float(value) for value in outcome[name].split())
    return Trial(row.configuration, row.scenario, row.trial, GoalOutcome(**outcome),
                 row.friction)


def finished_trials(path: Path, sweep: Sweep) -> dict[tuple[str, str, int], Trial]:
    """The trials `sweep` wrote to `path` before, by (configuration, scenario, trial), but
    those the stack could not run (ERROR), which a rerun runs again; ValueError if the CSV is
    of another kind or of another sweep (disturbance, seed or real-time factor)."""
    finished: dict[tuple[str, str, int], Trial] = {}
    for row in read_trials(path, StackRow):
        other = Sweep(**{f.name: getattr(row, f.name) for f in fields(Sweep)})
        if other != sweep:
            raise ValueError(f'{path} holds trials of disturbance {other.disturbance}, seed '
                             f'{other.seed}, real_time_factor {other.real_time_factor:g}: '
                             'start over with --fresh or choose another --csv')
        key = (row.configuration, row.scenario, row.trial)
        if row.state == STACK_ERROR:
            finished.pop(key, None)
        else:
            finished[key] = from_row(row)
    return finished


def log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run_scenario(scenario: Scenario, configuration: str, trials: int,
                 disturbance: DisturbanceSettings, timeout: float,
                 log_dir: Path, record: Callable[[Trial], None],
                 real_time_factor: float = 0.0, skip: Container[int] = ()) -> list[Trial]:
    """The trials of one scenario and configuration on one stack, but those in `skip` (run
    before), each passed to `record` as it ends; trials the stack could not run are ERROR.
    No stack starts if every trial is in `skip`."""
    if all(k in skip for k in range(trials)):
        return []
    # Run 1 is the sim bridge's start; trial k follows reset k + 1.
    frictions = run_frictions(scenario, disturbance, trials + 1)[1:]
    sim = {f'disturbance.{f.name}': getattr(disturbance, f.name)
           for f in fields(DisturbanceSettings)}
    overrides = {**CONFIGURATIONS[configuration],
                 SIM_BRIDGE: sim}
    done: list[Trial] = []
    try:
        with running_stack(scenario, log_dir, log, real_time_factor=real_time_factor,
                           overrides=overrides) as client:
            for k in range(trials):
                prefix = f'[{configuration} {scenario.name} trial {k + 1}/{trials}]'
                log(f'{prefix} {client.reset_sim()}')
                if k in skip:
                    log(f'{prefix} in the CSV already: skipped')
                    continue
                outcome = run_goal(client, timeout, lambda line: log(f'{prefix} {line}'))
                log(f'{prefix} {outcome.text()}')
                done.append(Trial(configuration, scenario.name, k, outcome, frictions[k]))
                record(done[-1])
    except (StackError, ContractError) as exc:
        log(f'[{configuration} {scenario.name}] stack failed: {exc}')
        reason = str(exc).splitlines()[0]
        ran = {t.trial for t in done}
        for k in range(trials):
            if k not in skip and k not in ran:
                done.append(Trial(configuration, scenario.name, k,
                                  GoalOutcome(STACK_ERROR, reason)))
                record(done[-1])
    return done


def _median(values: Sequence[float]) -> str:
    return f'{statistics.median(values):.2f}' if values else '-'


def _row(label: str, cell: list[Trial], paper: tuple[str, str]) -> str:
    good = [t.outcome for t in cell if t.outcome.succeeded]
    times = [o.task_time_s for o in good]
    causes = Counter(t.outcome.failure or t.outcome.state for t in cell
                     if not t.outcome.succeeded)
    failures = ', '.join(f'{cause} {n}' for cause, n in sorted(causes.items())) or '-'
    planning = [t.outcome.initial_planning_s for t in cell
                if not math.isnan(t.outcome.initial_planning_s)]
    stats = (f'{_median(times)} | '
             + (f'{np.percentile(times, 90):.2f}' if times else '-') + ' | '
             + (f'{statistics.mean(o.pokes_executed for o in good):.2f} | '
                f'{statistics.mean(o.replans for o in good):.2f}' if good else '- | -'))
    return (f'| {label} | {len(good) / len(cell):.2f} ({len(good)}/{len(cell)}) | {stats} | '
            f'{_median(planning)} | {failures} | {paper[0]} | {paper[1]} |')


def summary_table(trials: list[Trial], configurations: list[str], scenarios: list[str],
                  generated: set[str]) -> str:
    """Markdown: per configuration and named scenario (and all generated ones together):
    success, median and p90 task time, mean pokes and replans of the successes, median first
    planning time, failures by cause, beside the paper's PokeRRT mean task time and pokes."""
    lines = ['| configuration, scenario | success | median task s | p90 task s | mean pokes | '
             'mean replans | median first plan s | failures | paper PokeRRT task s | '
             'paper PokeRRT pokes |', '|---|---|---|---|---|---|---|---|---|---|']
    for configuration in configurations:
        for scenario in (s for s in scenarios if s not in generated):
            cell = [t for t in trials if t.configuration == configuration
                    and t.scenario == scenario]
            if cell:
                lines.append(_row(f'{configuration}, {scenario}', cell, (
                    paper_value(PAPER_TASK_TIME, 'pokerrt', scenario),
                    paper_value(PAPER_POKES, 'pokerrt', scenario))))
        cell = [t for t in trials if t.configuration == configuration
                and t.scenario in generated]
        if cell:
            label = f'{configuration}, generated ({len({t.scenario for t in cell})})'
            lines.append(_row(label, cell, ('-', '-')))
    return '\n'.join(lines)


def estimation_table(trials: list[Trial], pokes: int = 3) -> str:
    """Markdown: median (and p90) relative error of the executor's friction estimate after
    1..`pokes` pokes, over the trials that estimated, against two truths: the run's drawn
    friction, and the mean friction the simulated strikes so far met (the draw times the
    friction field where the object rested: what one friction can explain)."""
    lines = ['| after pokes | trials | median error vs run draw | p90 | '
             'median error vs friction met | p90 |', '|---|---|---|---|---|---|']
    for k in range(1, pokes + 1):
        done = [t for t in trials if len(t.outcome.friction_after) >= k
                and not math.isnan(t.outcome.friction_after[k - 1])]
        drawn = [abs(t.outcome.friction_after[k - 1] / t.friction - 1.0) for t in done]
        met = [abs(t.outcome.friction_after[k - 1]
                   / statistics.mean(t.outcome.strike_frictions[:k]) - 1.0)
               for t in done if len(t.outcome.strike_frictions) >= k]
        if done:
            lines.append(f'| {k} | {len(done)} | {error_spread(drawn)} | {error_spread(met)} |')
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='stack_benchmark', description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=5, help='goals per scenario')
    parser.add_argument('--random-trials', type=int, default=1,
                        help='goals per generated scenario')
    parser.add_argument('--scenarios', default='s1,s2,s3,s4,s5,s6')
    parser.add_argument('--seed', type=int, default=0, help='seed of the sim disturbance')
    parser.add_argument('--configurations', default='robust,nominal',
                        help=f"comma-separated, of {', '.join(CONFIGURATIONS)}")
    parser.add_argument('--disturbance', choices=sorted(DISTURBANCES), default='full')
    parser.add_argument('--timeout', type=float, default=900.0,
                        help='seconds per goal before it is cancelled; a backstop behind the '
                             "executor's own goal_timeout_s (default: 900)")
    parser.add_argument('--real-time-factor', type=float, default=0.0,
                        help='sim seconds per wall-clock second during strikes (default 0: as '
                             'fast as possible; 1: paced like the real arm)')
    parser.add_argument('--csv', type=Path, default=Path('bench_results/stack.csv'))
    parser.add_argument('--fresh', action='store_true',
                        help='start over instead of resuming from the CSV')
    parser.add_argument('--logs', type=Path, default=Path('bench_results/stack_logs'),
                        help='node logs, one directory per configuration and scenario')
    args = parser.parse_args(argv)
    configurations = args.configurations.split(',')
    unknown = sorted(set(configurations) - set(CONFIGURATIONS))
    if unknown:
        parser.error(f"unknown configurations: {', '.join(unknown)}")
    try:
        names = args.scenarios.split(',')
        paths = random_scenarios.expand(names)
        scenarios = [load_scenario(path) for path in paths]
    except (ScenarioError, ValueError) as exc:
        parser.error(str(exc))
    generated = {s.name for s, path in zip(scenarios, paths) if path not in names}
    disturbance = disturbance_settings(args.disturbance, args.seed)
    if args.fresh:
        args.csv.unlink(missing_ok=True)
    try:
        sweep = Sweep(args.disturbance, args.seed, args.real_time_factor)
        finished = finished_trials(args.csv, sweep)
    except ValueError as exc:
        parser.error(str(exc))
    counts = {s.name: args.random_trials if s.name in generated else args.trials
              for s in scenarios}
    trials = [t for (configuration, scenario, k), t in finished.items()
              if configuration in configurations and k < counts.get(scenario, 0)]
    if trials:
        log(f'{len(trials)} trials in {args.csv} already: resuming')
    interrupt_on_sigterm()
    interrupted = False
    table = TrialWriter(args.csv, StackRow)

    def record(trial: Trial) -> None:
        trials.append(trial)
        table.write(to_row(trial, sweep))

    try:
        for scenario in scenarios:
            for configuration in configurations:
                skip = {k for (c, s, k) in finished if (c, s) == (configuration, scenario.name)}
                run_scenario(scenario, configuration, counts[scenario.name], disturbance,
                             args.timeout, args.logs / configuration / scenario.name, record,
                             args.real_time_factor, skip)
    except KeyboardInterrupt:
        interrupted = True
        log('interrupted: reporting the trials done so far')
    finally:
        table.close()
    extras = ', '.join(f'{k} {v:g}' for k, v in DISTURBANCES[args.disturbance].items())
    print(f'\n## Stack benchmark: {args.trials} trials per scenario, disturbance '
          f'{args.disturbance} (friction and mass +-{disturbance.friction_sigma:.0%} per run, '
          f'tracker noise {disturbance.pose_noise_m * 1000:g} mm'
          + (f', {extras}' if extras else '') + f'), seed {args.seed}, sim real_time_factor '
          f'{args.real_time_factor:g}\n')
    print(summary_table(trials, configurations, [s.name for s in scenarios], generated))
    estimating = [t for t in trials if t.configuration == 'robust']
    if estimating:
        print('\nFriction estimate (robust configuration): relative error after 1, 2 and 3 pokes:\n')
        print(estimation_table(estimating))
    print('\nTask time = planning + execution (+ replanning) as the executor reports it; '
          'times, pokes and replans are over successful trials; first plan = planning time '
          'before the first poke. Failures by the executor\'s `failure` cause. Paper columns: '
          f'PokeRRT mean task time and mean pokes, SPEC §8. CSV: {args.csv}')
    return 1 if interrupted else 0


if __name__ == '__main__':
    sys.exit(main())
