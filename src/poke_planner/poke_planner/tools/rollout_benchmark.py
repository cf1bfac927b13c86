"""Speed-up from parallel rollouts: each request planned with 1 and with N rollout workers.

    make bench-rollouts SCENARIOS=s1,s2,s3,s4,s5,s6 SEEDS=5
    python -m poke_planner.tools.rollout_benchmark --scenarios s1,s5 --seeds 5 --workers 2

Both planners of a scenario are built and prepared first, and each solves one request (seed
100) before timing, so the models and the goal's maps exist: the table compares the search
alone. The two solve each seed in turn, in the same process, so machine load hits both
alike. "Same plan" counts the seeds whose plans have the same poses; a search the time
budget cuts short (informed PokeRRT's refinement) may differ.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_planner.planning import DEFAULT_PLANNER, make_planner
from poke_planner.planning.problem import PlanningProblem
from poke_planner.planning.settings import PlannerSettings
from poke_sim_bridge.propagator import SimPropagator

WARM_UP_SEED = 100


def compare(planner_name: str, scenario_name: str, seeds: int, workers: int,
            budget: float) -> str:
    """One Markdown row: median planning time with 1 and `workers` rollout workers."""
    scenario = load_scenario(scenario_name)
    problem = PlanningProblem.from_scenario(scenario)
    planners = [make_planner(planner_name, scenario, SimPropagator,
                             PlannerSettings(time_budget_s=budget, rollout_workers=count))
                for count in (1, workers)]
    try:
        for planner in planners:
            planner.prepare()
            planner.solve(problem, seed=WARM_UP_SEED)
        times: list[list[float]] = [[], []]
        same = 0
        for seed in range(seeds):
            plans = []
            for k, planner in enumerate(planners):
                started = time.perf_counter()
                plans.append(planner.solve(problem, seed=seed).plan)
                times[k].append(time.perf_counter() - started)
            same += plans[0] is not None and plans[0] == plans[1]
    finally:
        for planner in planners:
            planner.close()
    one, many = statistics.median(times[0]), statistics.median(times[1])
    return (f'| {planner_name} | {scenario.name} | {one:.2f} | {many:.2f} | {one / many:.2f} | '
            f'{same}/{seeds} |')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenarios', default='s1,s2,s3,s4,s5,s6')
    parser.add_argument('--planners', default=DEFAULT_PLANNER)
    parser.add_argument('--seeds', type=int, default=5)
    parser.add_argument('--workers', type=int, default=2, help='rollout workers to compare with 1')
    parser.add_argument('--budget', type=float, default=60.0, help='time budget per plan (s)')
    args = parser.parse_args(argv)
    if args.workers < 2 or args.seeds < 1:
        parser.error('need --workers >= 2 and --seeds >= 1')
    print(f'| planner | scenario | median s, 1 worker | median s, {args.workers} workers | '
          f'speed-up | same plan |\n|---|---|---|---|---|---|')
    try:
        for planner_name in args.planners.split(','):
            for scenario_name in args.scenarios.split(','):
                print(compare(planner_name, scenario_name, args.seeds, args.workers,
                              args.budget), flush=True)
    except (ScenarioError, ValueError) as exc:
        parser.error(str(exc))
    return 0


if __name__ == '__main__':
    sys.exit(main())
