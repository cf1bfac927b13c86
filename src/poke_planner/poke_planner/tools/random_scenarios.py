"""Seeded random scenarios in the project's schema: tables nobody tuned the planners for.

    python -m poke_planner.tools.random_scenarios --count 50 --seed 0 \
        [--out bench_results/scenarios] [--pictures]
    make bench-planner SCENARIOS=random:50            (random:COUNT or random:COUNT:SEED)

Scenario k of seed s is `random<s>-<k>` and depends on nothing but (s, k). What varies, in
ranges a lab's table could have (docs/scenario_schema.md has the schema):
- the object: footprint 7-12 x 9-18 cm, 4-8 cm tall, 60-200 g, friction 0.2-0.5;
- the start: 0.35-0.70 m from robot 1, within ±35° of its x axis, any yaw;
- the goal: 0.55-0.80 m from robot 1 and at least 0.2 m from the start, tolerance 4-6 cm;
  in one scenario in seven it lies beyond robot 1's reach (0.86-0.93 m, robot 2 moved back
  as in S6), where only a poke gets the object;
- up to four box obstacles (5-12 cm, 8-12 cm tall, any yaw) between the robots, clear of the
  start and of the goal region;
- in one scenario in five, a divider along x between start and goal (15 cm high, as S5's)
  with a tunnel robot 1 can poke through: 2-4 cm higher than the object and 4-8 cm wider
  than its diagonal, and at most one obstacle besides.
The kind (beyond reach, divider) is drawn once per scenario; draws that break a rule
(overlaps, a blocked start or goal) are drawn again from the same stream, so the set is
reproducible and the kinds keep their shares. Every file is checked by `load_scenario`.
"""
from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

from poke_interfaces_py.geometry import convex_polygons_overlap, rectangle_corners
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario

PREFIX = 'random:'
DEFAULT_DIR = Path('bench_results/scenarios')
TABLE_Y = (-0.5, 0.5)
MAX_DRAWS = 1000
WALL_HEIGHT = 0.15
"""A divider's height, S5's: a taller wall meets the Panda's elbow when it strikes beside it."""


def _object(rng: np.random.Generator) -> dict:
    return {'size': [round(float(rng.uniform(0.07, 0.12)), 3),
                     round(float(rng.uniform(0.09, 0.18)), 3),
                     round(float(rng.uniform(0.04, 0.08)), 3)],
            'mass': round(float(rng.uniform(0.06, 0.20)), 3),
            'friction': round(float(rng.uniform(0.2, 0.5)), 3)}


def _polar(rng: np.random.Generator, radii: tuple[float, float],
           bearing: float) -> tuple[float, float]:
    r, angle = rng.uniform(*radii), rng.uniform(-bearing, bearing)
    return round(float(r * math.cos(angle)), 3), round(float(r * math.sin(angle)), 3)


def _footprint(center: Sequence[float], size: Sequence[float], yaw: float,
               grow: float = 0.0) -> list[tuple[float, float]]:
    return rectangle_corners((center[0], center[1]), (size[0] + 2 * grow, size[1] + 2 * grow),
                             yaw)


def _draw(rng: np.random.Generator, index: int, seed: int, beyond_reach: bool,
          with_divider: bool) -> dict:
    """One candidate scenario mapping of its kind (it may still break a rule: `_acceptable`)."""
    obj = _object(rng)
    start_yaw = round(float(rng.uniform(-math.pi, math.pi)), 3)
    tolerance = round(float(rng.uniform(0.04, 0.06)), 3)
    if with_divider:
        side = 1.0 if rng.random() < 0.5 else -1.0
        start = (round(float(rng.uniform(0.40, 0.60)), 3),
                 round(float(side * rng.uniform(0.17, 0.30)), 3))
        goal = (round(float(rng.uniform(0.55, 0.75)), 3),
                round(float(-side * rng.uniform(0.17, 0.30)), 3))
    else:
        start = _polar(rng, (0.35, 0.70), math.radians(35.0))
        goal = _polar(rng, (0.86, 0.93) if beyond_reach else (0.55, 0.80), math.radians(30.0))
    table_x = [0.15, 1.55 if beyond_reach else 1.35]
    robot2_x = 1.70 if beyond_reach else 1.50
    scenario = {
        'name': f'random{seed}-{index:03d}',
        'description': f'Generated scenario {index} of seed {seed}.',
        'table': {'x': table_x, 'y': list(TABLE_Y), 'friction': 1.0},
        'robots': [{'name': 'robot1', 'base': [0.0, 0.0, 0.0]},
                   {'name': 'robot2', 'base': [robot2_x, 0.0, math.pi]}],
        'object': {**obj, 'start': [start[0], start[1], start_yaw]},
        'goal': {'position': list(goal), 'tolerance': tolerance},
    }
    if with_divider:
        tunnel_height = round(obj['size'][2] + float(rng.uniform(0.02, 0.04)), 3)
        diagonal = math.hypot(*obj['size'][:2])
        scenario['divider'] = {
            'along': 'x', 'at': 0.0, 'thickness': 0.04,
            'height': round(max(WALL_HEIGHT, tunnel_height + 0.03), 3),
            'tunnel': {'center': round(float(rng.uniform(0.42, 0.60)), 3),
                       'width': round(diagonal + float(rng.uniform(0.04, 0.08)), 3),
                       'height': tunnel_height}}
    count = int(rng.integers(0, 2 if with_divider else 5))
    scenario['obstacles'] = [
        {'center': [round(float(rng.uniform(0.30, 1.10)), 3),
                    round(float(rng.uniform(-0.40, 0.40)), 3)],
         'size': [round(float(rng.uniform(0.05, 0.12)), 3),
                  round(float(rng.uniform(0.05, 0.12)), 3),
                  round(float(rng.uniform(0.08, 0.12)), 3)],
         'yaw': round(float(rng.uniform(-math.pi, math.pi)), 3)}
        for _ in range(count)]
    return scenario


def _acceptable(scenario: dict) -> bool:
    """Start and goal far enough apart, both with room for the object on the table in any
    orientation; obstacles clear of each other, the start, the goal region and the divider;
    start and goal clear of the divider's wall."""
    obj, goal = scenario['object'], scenario['goal']
    start, size = obj['start'], obj['size']
    if math.dist(start[:2], goal['position']) < 0.2:
        return False
    half_diagonal = math.hypot(size[0], size[1]) / 2.0
    (x_min, x_max), (y_min, y_max) = scenario['table']['x'], scenario['table']['y']
    room = half_diagonal + 0.02
    for x, y in (start[:2], goal['position']):
        if not (x_min + room <= x <= x_max - room and y_min + room <= y <= y_max - room):
            return False
    start_area = _footprint(start, size, start[2], grow=0.03)
    goal_area = _footprint(goal['position'], (2 * (goal['tolerance'] + half_diagonal),) * 2,
                           0.0)
    placed: list[list[tuple[float, float]]] = []
    for obstacle in scenario['obstacles']:
        area = _footprint(obstacle['center'], obstacle['size'], obstacle['yaw'])
        grown = _footprint(obstacle['center'], obstacle['size'], obstacle['yaw'], grow=0.02)
        if (convex_polygons_overlap(area, start_area) or convex_polygons_overlap(area, goal_area)
                or any(convex_polygons_overlap(grown, other) for other in placed)
                or math.hypot(*obstacle['center']) < 0.30):
            return False
        if 'divider' in scenario and abs(obstacle['center'][1]) < 0.12:
            return False
        placed.append(grown)
    if 'divider' in scenario:
        clearance = half_diagonal + scenario['divider']['thickness'] / 2.0 + 0.02
        if min(abs(start[1]), abs(goal['position'][1])) < clearance:
            return False
    return True


def generate(count: int, seed: int) -> list[dict]:
    """`count` scenario mappings of `seed`, each acceptable (see the module docstring)."""
    scenarios = []
    for index in range(count):
        rng = np.random.default_rng([seed, index])
        beyond_reach = bool(rng.random() < 1.0 / 7.0)  # the kind is drawn once per scenario
        with_divider = bool(not beyond_reach and rng.random() < 0.2)
        for _ in range(MAX_DRAWS):
            candidate = _draw(rng, index, seed, beyond_reach, with_divider)
            if _acceptable(candidate):
                scenarios.append(candidate)
                break
        else:
            raise RuntimeError(f'no acceptable scenario {index} of seed {seed} in '
                               f'{MAX_DRAWS} draws')
    return scenarios


def write_scenarios(count: int, seed: int, directory: Path = DEFAULT_DIR) -> list[Path]:
    """Write the scenarios of (count, seed) as YAML files in `directory`, each checked by the
    loader; their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for scenario in generate(count, seed):
        path = directory / f"{scenario['name']}.yaml"
        path.write_text(f"# Generated by poke_planner.tools.random_scenarios (seed {seed}).\n"
                        + yaml.safe_dump(scenario, sort_keys=False, default_flow_style=None))
        load_scenario(str(path))
        paths.append(path)
    return paths


def expand(names: Sequence[str], directory: Path = DEFAULT_DIR) -> list[str]:
    """Scenario names with every `random:COUNT[:SEED]` replaced by the paths of its files."""
    expanded = []
    for name in names:
        if not name.startswith(PREFIX):
            expanded.append(name)
            continue
        fields = name[len(PREFIX):].split(':')
        problem = ScenarioError(f'{name!r}: expected random:COUNT or random:COUNT:SEED with '
                                'COUNT >= 1 and SEED >= 0')
        try:
            count, seed = int(fields[0]), int(fields[1]) if len(fields) > 1 else 0
        except ValueError:
            raise problem from None
        if count < 1 or seed < 0 or len(fields) > 2:
            raise problem
        expanded += [str(path) for path in write_scenarios(count, seed, directory)]
    return expanded


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--count', type=int, default=50)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--out', type=Path, default=DEFAULT_DIR)
    parser.add_argument('--pictures', action='store_true',
                        help='also draw each scenario (PNG next to its file)')
    args = parser.parse_args(argv)
    for path in write_scenarios(args.count, args.seed, args.out):
        print(path)
        if args.pictures:
            from poke_sim_bridge.scene_pictures import scene_figure
            scenario: Scenario = load_scenario(str(path))
            scene_figure(scenario).savefig(path.with_suffix('.png'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
