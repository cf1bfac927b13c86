"""Planner benchmark: every planner x scenario, N seeded trials from the scenario's start.

`make bench-planner TRIALS=20 SCENARIOS=s1,s3 PLANNERS=pokerrt,pokerrt_star` runs it on
worker processes (both cores by default), prints progress, a Markdown table with the paper's
numbers beside ours, and writes a CSV. A success counts only if the plan, replayed from the
start in a fresh world, ends in the goal region (`plan_check.replay_plan`).
"""
from __future__ import annotations

import argparse
import csv
import multiprocessing
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import Planner, make_planner
from poke_planner.planning.plan_check import replay_plan
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

# SPEC §8: mean task time (s) and mean pokes of the published results, per scenario.
PAPER_TASK_TIME = {
    'pokerrt': (49.69, 196.54, 167.55, 64.14, 116.35, 171.77),
    'pokerrt_star': (46.43, 212.74, 232.42, 70.47, 132.62, 130.01),
}
PAPER_POKES = {
    'pokerrt': (6.10, 8.21, 7.94, 6.77, 4.56, 8.17),
    'pokerrt_star': (3.93, 4.62, 4.49, 4.76, 3.71, 3.65),
}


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


_planners: dict[tuple[str, str], Planner] = {}


def run_trial(job: tuple[str, str, int, float]) -> Trial:
    """Solve one seeded problem (in a worker process, reusing that worker's planners)."""
    planner_name, scenario_name, seed, budget = job
    key = (planner_name, scenario_name)
    if key not in _planners:
        scenario = load_scenario(scenario_name)
        _planners[key] = make_planner(planner_name, scenario, SimPropagator,
                                      PlannerSettings(time_budget_s=budget))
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
    return Trial(planner_name, scenario_name, seed, result.status.value, verified, problem_text,
                 result.stats.planning_time_s, result.plan.num_pokes if result.plan else 0,
                 result.stats.num_nodes, result.stats.simulated_pokes)


def summary_table(trials: list[Trial], planners: list[str], scenarios: list[str]) -> str:
    lines = ['| planner | scenario | success | median plan s | p90 plan s | mean pokes | '
             'mean nodes | mean sim pokes | paper task s | paper pokes |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for planner in planners:
        for scenario in scenarios:
            cell = [t for t in trials if t.planner == planner and t.scenario == scenario]
            if not cell:
                continue
            good = [t for t in cell if t.verified]
            times = [t.planning_time_s for t in cell]
            index = int(scenario[1:]) - 1 if scenario[1:].isdigit() else -1
            paper_time = PAPER_TASK_TIME.get(planner, ())[index:index + 1] if index >= 0 else ()
            paper_pokes = PAPER_POKES.get(planner, ())[index:index + 1] if index >= 0 else ()
            lines.append(
                f'| {planner} | {scenario} | {len(good) / len(cell):.2f} ({len(good)}/{len(cell)}) | '
                f'{statistics.median(times):.2f} | {np.percentile(times, 90):.2f} | '
                + (f'{statistics.mean(t.pokes for t in good):.2f}' if good else '-') + ' | '
                + f'{statistics.mean(t.nodes for t in cell):.0f} | '
                f'{statistics.mean(t.simulated_pokes for t in cell):.0f} | '
                + (f'{paper_time[0]:.2f}' if paper_time else '-') + ' | '
                + (f'{paper_pokes[0]:.2f}' if paper_pokes else '-') + ' |')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=20)
    parser.add_argument('--scenarios', default='s1,s2,s3,s4,s5,s6')
    parser.add_argument('--planners', default='pokerrt,pokerrt_star')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--budget', type=float, default=240.0, help='time budget per plan (s)')
    parser.add_argument('--csv', default='bench_results/planner.csv')
    args = parser.parse_args(argv)
    planners, scenarios = args.planners.split(','), args.scenarios.split(',')
    jobs = [(p, s, seed, args.budget) for p in planners for s in scenarios
            for seed in range(args.trials)]
    trials: list[Trial] = []
    with multiprocessing.get_context('spawn').Pool(args.workers) as pool:
        for trial in pool.imap_unordered(run_trial, jobs):
            trials.append(trial)
            outcome = f'{trial.pokes} pokes' if trial.verified else f'{trial.status}: {trial.reason}'
            print(f'[{len(trials)}/{len(jobs)}] {trial.planner} {trial.scenario} seed {trial.seed}: '
                  f'{outcome} in {trial.planning_time_s:.2f} s', file=sys.stderr, flush=True)
    trials.sort(key=lambda t: (t.planner, t.scenario, t.seed))
    path = Path(args.csv)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(Trial.__dataclass_fields__)
        for t in trials:
            writer.writerow([getattr(t, name) for name in Trial.__dataclass_fields__])
    print(f'\n## Planner benchmark: {args.trials} trials per cell, budget {args.budget:.0f} s, '
          f'{args.workers} workers\n')
    print(summary_table(trials, planners, scenarios))
    print(f'\nPaper columns: mean task time (planning + execution) and mean pokes, SPEC §8. '
          f'CSV: {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
