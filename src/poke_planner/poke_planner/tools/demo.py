"""The demo: one recorded goal on the whole stack, then its report.

    python -m poke_planner.tools.demo --scenario s3 [--runs-dir runs] \
        [--real-time-factor 1.0] [--timeout 900]
    demo_runner ...                    (the same, as an installed console script)
    make demo SCENARIO=s3              (builds first)

Creates `<runs-dir>/<YYYYmmdd-HHMMSS>-<scenario>/`, starts recorder_node (bag in `bag/`),
sim_bridge_node, planner_node and executor_node from the installed executables (node logs
in `logs/`), sends the scenario's goal, prints progress until the executor reaches a
terminal state or the timeout, stops the stack (recorder first, so the bag is closed),
prints the run report's summary, draws `report.png` (both from the bag alone, as
`run_report` does) and prints the result. Exit code 0 if
the goal SUCCEEDED, else 1. Ctrl-C or SIGTERM stops the stack the same clean way.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.validation import ContractError
from poke_planner.recording.run_report import RunReportError, report
from poke_planner.tools.stack_client import StackError
from poke_planner.tools.stack_session import (
    GoalOutcome, interrupt_on_sigterm, run_goal, running_stack,
)


def say(line: str) -> None:
    print(line, flush=True)


def make_run_dir(runs_dir: Path, scenario: Scenario) -> Path:
    """A new `<runs_dir>/<YYYYmmdd-HHMMSS>-<scenario name>` directory."""
    run_dir = runs_dir / f"{time.strftime('%Y%m%d-%H%M%S')}-{scenario.name}"
    run_dir.mkdir(parents=True)
    return run_dir


def report_run(run_dir: Path) -> bool:
    """Print the bag's summary and draw `report.png`; False if the bag cannot be read."""
    try:
        lines = report(run_dir / 'bag', run_dir / 'report.png')
    except RunReportError as exc:
        say(f'no report: {exc}')
        return False
    say('\n'.join(lines))
    return True


def main(argv: Sequence[str] | None = None) -> int:
    """Run the demo (see the module docstring); 0 if the goal SUCCEEDED."""
    parser = argparse.ArgumentParser(prog='demo_runner', description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenario', default='s3', help='scenario name (s1..s6) or file')
    parser.add_argument('--runs-dir', type=Path, default=Path('runs'),
                        help='where the run directory is created (default: runs)')
    parser.add_argument('--real-time-factor', type=float, default=1.0,
                        help='sim seconds per wall-clock second during strikes; 0 = as fast '
                             'as possible (default: 1.0)')
    parser.add_argument('--timeout', type=float, default=900.0,
                        help='seconds to wait for a terminal state before cancelling '
                             '(default: 900)')
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        parser.error(str(exc))
    interrupt_on_sigterm()
    run_dir = make_run_dir(args.runs_dir, scenario)
    say(f'run directory: {run_dir}')
    outcome: GoalOutcome | None = None
    try:
        with running_stack(scenario, run_dir / 'logs', say,
                           real_time_factor=args.real_time_factor,
                           bag_dir=run_dir / 'bag') as client:
            outcome = run_goal(client, args.timeout, say)
    except KeyboardInterrupt:
        say('interrupted: the stack is stopped')
    except (StackError, ContractError) as exc:
        say(f'error: {exc}')
    try:
        report_run(run_dir)
    except KeyboardInterrupt:  # the stack is down and the bag closed: just stop here
        say('interrupted: report skipped')
        return 1
    say('')
    say(f'scenario {scenario.name}: '
        + ('no outcome' if outcome is None else outcome.text()))
    success = outcome is not None and outcome.succeeded
    say(f'success: {"yes" if success else "no"}; run directory {run_dir}')
    return 0 if success else 1


if __name__ == '__main__':
    sys.exit(main())
