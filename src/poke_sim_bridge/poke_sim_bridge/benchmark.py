"""Benchmark of the poke simulator: cost of one simulated poke, travel over strike speeds.

`make bench-sim` runs it. Timings are medians over several repeats because the machine is
shared; displacements are deterministic.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario_loader import load_scenario
from poke_interfaces_py.geometry import face_poke
from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.world import PokeWorld

D_EXTEND = 0.03
SPEEDS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
# Strike directions in the object frame: the face struck and the direction of travel.
DIRECTIONS = ((2, '+x (radial, away from robot 1)'), (3, '+y (tangential)'))


def poke_cost_ms(simulator: PokeSimulator, start: PlanarPose, pokes: int,
                 rng: np.random.Generator) -> tuple[float, float]:
    """Mean wall time per poke (ms) over `pokes` random centred-ish pokes, and the ok fraction."""
    size, height = simulator.world.scenario.object.size, simulator.world.scenario.object.half_height
    actions = [face_poke(start, size, int(rng.integers(4)), float(rng.uniform(0.3, 0.7)),
                         D_EXTEND, height, offset=float(rng.uniform(-0.03, 0.03)))
               for _ in range(pokes)]
    began = time.perf_counter()
    ok = sum(simulator.simulate(start, action).ok for action in actions)
    return (time.perf_counter() - began) / pokes * 1000.0, ok / pokes


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--scenario', default='s1')
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--pokes', type=int, default=40)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    start = PlanarPose(0.55, 0.0, 0.0)
    rng = np.random.default_rng(args.seed)
    with PokeWorld(scenario) as world:
        simulator = PokeSimulator(world)
        runs = [poke_cost_ms(simulator, start, args.pokes, rng) for _ in range(args.repeats)]
        costs = [cost for cost, _ in runs]
        print(f'## Poke simulator ({scenario.name}, object {scenario.object.mass * 1000:.0f} g, '
              f'mu {scenario.object.friction * scenario.table.friction:.2f}, 240 Hz)\n')
        print(f'cost of one simulated poke (IK + feasibility + strike + slide): median '
              f'{statistics.median(costs):.2f} ms over {args.repeats} runs of {args.pokes} pokes '
              f'(min {min(costs):.2f}, max {max(costs):.2f}); usable pokes {runs[0][1]:.0%}\n')
        print(f'Centred pokes from ({start.x:.2f}, {start.y:.2f}), d_extend {D_EXTEND} m:\n')
        print('| speed m/s | ' + ' | '.join(f'travel {name}' for _, name in DIRECTIONS) + ' |')
        print('|---|' + '---|' * len(DIRECTIONS))
        for speed in SPEEDS:
            cells = []
            for face, _ in DIRECTIONS:
                outcome = simulator.simulate(start, face_poke(start, scenario.object.size, face, speed,
                                                              D_EXTEND, scenario.object.half_height))
                cells.append(f'{outcome.final_pose.distance_to(start) * 100:.1f} cm'
                             if outcome.ok else f'refused: {outcome.reason[:48]}')
            print(f'| {speed:.1f} | ' + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
