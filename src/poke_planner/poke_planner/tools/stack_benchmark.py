"""Stack benchmark: N goals per scenario through the whole running stack, disturbance on.

    make bench-stack TRIALS=5 SCENARIOS=s1,s2,s3,s4,s5,s6
    python -m poke_planner.tools.stack_benchmark --trials 5 --scenarios s1,s3 [--seed 0]

Per scenario it starts one stack (`stack_session.running_stack`, no recorder) whose sim
bridge runs as fast as possible (real_time_factor 0) with its disturbance enabled and seeded
with `--seed`. Every trial resets the sim (/poke_sim/reset), which puts the object back at
the start and draws the next friction and mass from the seeded stream, so trial k always
meets the same disturbance; then it sends the scenario's goal and waits for the executor's
terminal state. It prints progress, a Markdown table with the paper's PokeRRT numbers
(SPEC §8) beside ours, and writes a CSV with one row per trial.
"""
from __future__ import annotations

import argparse
import csv
import statistics
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.validation import ContractError
from poke_planner.tools.planner_benchmark import PAPER_POKES, PAPER_TASK_TIME, paper_value
from poke_planner.tools.stack_client import StackError
from poke_planner.tools.stack_session import (
    GoalOutcome, interrupt_on_sigterm, run_goal, running_stack,
)

STACK_ERROR = 'ERROR'
"""`GoalOutcome.state` of a trial that could not run because the stack failed."""


@dataclass(frozen=True)
class Trial:
    scenario: str
    trial: int
    outcome: GoalOutcome


def log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run_scenario(scenario: Scenario, trials: int, seed: int, timeout: float,
                 log_dir: Path) -> list[Trial]:
    """All trials of one scenario on one stack; trials the stack could not run are ERROR."""
    done: list[Trial] = []
    try:
        with running_stack(scenario, log_dir, log, real_time_factor=0.0,
                           disturbance_seed=seed) as client:
            for k in range(trials):
                prefix = f'[{scenario.name} trial {k + 1}/{trials}]'
                log(f'{prefix} {client.reset_sim()}')
                outcome = run_goal(client, timeout,
                                          lambda line: log(f'{prefix} {line}'))
                log(f'{prefix} {outcome.text()}')
                done.append(Trial(scenario.name, k, outcome))
    except (StackError, ContractError) as exc:
        log(f'[{scenario.name}] stack failed: {exc}')
        reason = str(exc).splitlines()[0]
        done += [Trial(scenario.name, k, GoalOutcome(STACK_ERROR, reason))
                 for k in range(len(done), trials)]
    return done


def summary_table(trials: list[Trial], scenarios: list[str]) -> str:
    """Markdown: per scenario success rate, then median task time, mean pokes and replans
    of the successful trials, beside the paper's PokeRRT mean task time and pokes."""
    lines = ['| scenario | success | median task s | mean pokes | mean replans | '
             'paper PokeRRT task s | paper PokeRRT pokes |',
             '|---|---|---|---|---|---|---|']
    for scenario in scenarios:
        cell = [t.outcome for t in trials if t.scenario == scenario]
        if not cell:
            continue
        good = [o for o in cell if o.succeeded]
        if good:
            stats = (f'{statistics.median(o.task_time_s for o in good):.2f} | '
                     f'{statistics.mean(o.pokes_executed for o in good):.2f} | '
                     f'{statistics.mean(o.replans for o in good):.2f}')
        else:
            stats = '- | - | -'
        lines.append(f'| {scenario} | {len(good) / len(cell):.2f} ({len(good)}/{len(cell)}) | '
                     f'{stats} | {paper_value(PAPER_TASK_TIME, "pokerrt", scenario)} | '
                     f'{paper_value(PAPER_POKES, "pokerrt", scenario)} |')
    return '\n'.join(lines)


def write_csv(path: Path, trials: list[Trial]) -> None:
    """One row per trial: scenario, trial, then every GoalOutcome field."""
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = [f.name for f in fields(GoalOutcome)]
    with path.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['scenario', 'trial', *columns, 'succeeded'])
        for t in trials:
            row = asdict(t.outcome)
            writer.writerow([t.scenario, t.trial, *(row[c] for c in columns),
                             t.outcome.succeeded])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='stack_benchmark', description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=5, help='goals per scenario')
    parser.add_argument('--scenarios', default='s1,s2,s3,s4,s5,s6')
    parser.add_argument('--seed', type=int, default=0, help='seed of the sim disturbance')
    parser.add_argument('--timeout', type=float, default=900.0,
                        help='seconds per goal before it is cancelled; a backstop behind the '
                             "executor's own goal_timeout_s (default: 900)")
    parser.add_argument('--csv', type=Path, default=Path('bench_results/stack.csv'))
    parser.add_argument('--logs', type=Path, default=Path('bench_results/stack_logs'),
                        help='node logs, one directory per scenario')
    args = parser.parse_args(argv)
    try:
        scenarios = [load_scenario(name) for name in args.scenarios.split(',')]
    except ScenarioError as exc:
        parser.error(str(exc))
    interrupt_on_sigterm()
    trials: list[Trial] = []
    interrupted = False
    try:
        for scenario in scenarios:
            trials += run_scenario(scenario, args.trials, args.seed, args.timeout,
                                   args.logs / scenario.name)
    except KeyboardInterrupt:
        interrupted = True
        log('interrupted: reporting the trials done so far')
    write_csv(args.csv, trials)
    print(f'\n## Stack benchmark: {args.trials} trials per scenario, disturbance seed '
          f'{args.seed}, sim real_time_factor 0\n')
    print(summary_table(trials, [s.name for s in scenarios]))
    print('\nTask time = planning + execution (+ replanning) as the executor reports it; '
          'times, pokes and replans are over successful trials. Paper columns: PokeRRT mean '
          f'task time and mean pokes, SPEC §8. CSV: {args.csv}')
    return 1 if interrupted else 0


if __name__ == '__main__':
    sys.exit(main())
