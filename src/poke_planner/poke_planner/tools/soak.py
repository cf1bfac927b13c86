"""Soak test of planner_node: N plan requests from this process, memory and latency over time.

    make soak REQUESTS=1000
    python -m poke_planner.tools.soak --requests 1000 [--scenario s1] [--seed 0] \\
        [--time-budget 10] [--malformed-every 7] [--report-every 100]

It starts the installed planner_node (config/planner.yaml, the given time budget) in a ROS
domain of its own, and from this separate process sends one request after another, each to
a random goal in free space on the table within robot 1's reach, from the scenario's start;
every `--malformed-every`-th request is broken in one of the ways a client gets it wrong
(NaN or huge goal, inf start, zero quaternion, wrong frame, NaN tolerance). Every
`--report-every` requests it prints a row: resident memory of the planner and its rollout
workers (VmRSS from /proc), the latency percentiles of the requests since the last row, and
the answers by result word; at the end the growth after warm-up (from the first row on).
Random goals come from a generator seeded with `--seed`.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.srv import GetPlan

from poke_interfaces_py.conversions import ns_to_stamp, planar_pose_to_pose_stamped
from poke_interfaces_py.domain import PlanarPose, PlanResult
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_planner.planning.validity import PoseValidity
from poke_planner.tools.launcher import PLANNER, NodeSpec, Stack
from poke_planner.tools.stack_client import StackClient, StackError
from poke_planner.tools.stack_session import interrupt_on_sigterm, params_file

REACH = 0.8
"""Goals lie within this distance (m) of robot 1's base: where its pokes can land."""
ANSWER_TIMEOUT_MARGIN_S = 30.0
REFUSALS = {PlanResult.INVALID_REQUEST.value, PlanResult.INVALID_START.value,
            PlanResult.INVALID_GOAL.value}
"""The answers a malformed request must get (a huge goal is well formed but off the table)."""


def _stamped(pose: PlanarPose, height: float, stamp_ns: int) -> PoseStamped:
    return planar_pose_to_pose_stamped(pose, ns_to_stamp(stamp_ns), height)


def _nan_goal(request: GetPlan.Request) -> None:
    request.goal.pose.position.x = math.nan


def _huge_goal(request: GetPlan.Request) -> None:
    request.goal.pose.position.x = 1e300


def _inf_start(request: GetPlan.Request) -> None:
    request.start.pose.position.y = math.inf


def _zero_quaternion(request: GetPlan.Request) -> None:
    request.goal.pose.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)


def _wrong_frame(request: GetPlan.Request) -> None:
    request.goal.header.frame_id = 'map'


def _nan_tolerance(request: GetPlan.Request) -> None:
    request.tolerance = math.nan


BREAKAGES: tuple[Callable[[GetPlan.Request], None], ...] = (
    _nan_goal, _huge_goal, _inf_start, _zero_quaternion, _wrong_frame, _nan_tolerance)
"""The ways a malformed request is broken, taken in turn."""


def random_goal(scenario: Scenario, rng: np.random.Generator) -> PlanarPose:
    """A goal position where the object fits (on the table, clear of obstacles) within REACH
    of robot 1's base."""
    validity, table = PoseValidity(scenario), scenario.table
    base = scenario.poking_robot.base
    while True:
        pose = PlanarPose(float(rng.uniform(table.x_min, table.x_max)),
                          float(rng.uniform(table.y_min, table.y_max)), 0.0)
        if math.hypot(pose.x - base[0], pose.y - base[1]) <= REACH and \
                validity.problem(pose) is None:
            return pose


def requests(scenario: Scenario, count: int, malformed_every: int, seed: int
             ) -> list[tuple[GetPlan.Request, bool]]:
    """`count` requests with distinct start stamps (their request_id), and whether each is
    malformed."""
    rng = np.random.default_rng(seed)
    height = scenario.object.half_height
    made = []
    for k in range(count):
        request = GetPlan.Request(start=_stamped(scenario.object.start, height, k + 1),
                                  goal=_stamped(random_goal(scenario, rng), height, k + 1))
        malformed = malformed_every > 0 and (k + 1) % malformed_every == 0
        if malformed:
            BREAKAGES[(k // malformed_every) % len(BREAKAGES)](request)
        made.append((request, malformed))
    return made


def resident_mb(pid: int) -> float:
    """VmRSS of a process and all its descendants (the planner's rollout workers), in MB."""
    total, todo = 0, [pid]
    while todo:
        current = todo.pop()
        try:
            status = Path(f'/proc/{current}/status').read_text()
            children = Path(f'/proc/{current}/task/{current}/children').read_text().split()
        except OSError:  # ended meanwhile
            continue
        total += next((int(line.split()[1]) for line in status.splitlines()
                       if line.startswith('VmRSS:')), 0)
        todo += [int(child) for child in children]
    return total / 1024.0


def _scenario(name: str) -> Scenario:
    """The scenario of the --scenario argument; argparse reports a bad one."""
    try:
        return load_scenario(name)
    except ScenarioError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _percentile(values: Sequence[float], q: float) -> str:
    return f'{np.percentile(values, q) * 1000:.0f}' if values else '-'


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='soak', description=__doc__.split('\n\n')[0])
    parser.add_argument('--requests', type=int, default=1000)
    parser.add_argument('--scenario', type=_scenario, default='s1',
                        help='scenario name (s1..s6) or file (default: s1)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the random goals')
    parser.add_argument('--time-budget', type=float, default=10.0,
                        help="the planner's time_budget_s (default: 10)")
    parser.add_argument('--malformed-every', type=int, default=7,
                        help='every k-th request is malformed (0: none)')
    parser.add_argument('--report-every', type=int, default=100)
    parser.add_argument('--logs', type=Path, default=Path('bench_results/soak_logs'))
    args = parser.parse_args(argv)
    scenario = args.scenario
    interrupt_on_sigterm()
    stack = Stack(args.logs)
    client = None
    try:
        stack.start(NodeSpec('poke_planner', PLANNER,
                             [str(params_file('poke_planner', 'planner'))],
                             {'scenario': scenario.source, 'time_budget_s': args.time_budget}))
        client = StackClient(stack, scenario)
        client.wait_ready()
        return _soak(client, stack.processes[PLANNER].pid, scenario, args)
    except StackError as exc:
        print(f'soak: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('soak: interrupted', file=sys.stderr)
        return 1
    finally:
        if client is not None:
            client.close()
        stack.stop_all()


def _soak(client: StackClient, pid: int, scenario: Scenario, args: argparse.Namespace) -> int:
    print(f'## Soak: {args.requests} plan requests to planner_node ({scenario.name}, time '
          f'budget {args.time_budget:g} s, every {args.malformed_every}th malformed, goals '
          f'seed {args.seed})\n')
    print('| requests | planner RSS MB | p50 ms | p95 ms | max ms | answers since last row |')
    print('|---|---|---|---|---|---|')
    memory = [(0, resident_mb(pid))]
    print(f'| 0 | {memory[0][1]:.1f} | - | - | - | - |', flush=True)
    latencies: list[float] = []
    answers: Counter[str] = Counter()
    refused_malformed = total_malformed = 0
    timeout = args.time_budget + ANSWER_TIMEOUT_MARGIN_S
    for k, (request, malformed) in enumerate(
            requests(scenario, args.requests, args.malformed_every, args.seed), start=1):
        sent = time.monotonic()
        response, status = client.call_plan(request, timeout)
        latencies.append(time.monotonic() - sent)
        answers[status.message] += 1
        if malformed:
            total_malformed += 1
            refused_malformed += status.message in REFUSALS and not response.plan.poses
        if k % args.report_every == 0 or k == args.requests:
            memory.append((k, resident_mb(pid)))
            words = ', '.join(f'{word} {n}' for word, n in sorted(answers.items()))
            print(f'| {k} | {memory[-1][1]:.1f} | {_percentile(latencies, 50)} | '
                  f'{_percentile(latencies, 95)} | {max(latencies) * 1000:.0f} | {words} |',
                  flush=True)
            latencies, answers = [], Counter()
    warm = memory[1][1] if len(memory) > 2 else memory[0][1]
    print(f'\nResident memory: {memory[0][1]:.1f} MB at start, {warm:.1f} MB after the first '
          f'{memory[1][0]} requests (warm-up), {memory[-1][1]:.1f} MB after {memory[-1][0]}: '
          f'growth after warm-up {memory[-1][1] - warm:+.1f} MB. Malformed requests refused '
          f'(INVALID_*): {refused_malformed}/{total_malformed}.')
    return 0 if refused_malformed == total_malformed else 1


if __name__ == '__main__':
    sys.exit(main())
