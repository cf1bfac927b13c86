"""Top-view pictures of the scenarios, in the style of the paper's Fig. 3.

    python -m poke_sim_bridge.scene_pictures --out docs/scenarios [--scenarios s1,s2]

writes `<out>/<name>.png` per scenario: table, obstacles, divider (tunnel hatched), object
start footprint with its heading, goal region, robot bases, and each robot's reachable
region at strike height (robot 1 orange, robot 2 green) computed with PyBullet IK by
`poke_sim_bridge.reachability`. `draw_scenario` draws onto any Axes, so run reports can put
planned and executed paths on top of the same picture.
"""
from __future__ import annotations

import argparse
import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario, scenario_names

ROBOT_COLOURS = ('tab:orange', 'tab:green', 'tab:purple', 'tab:brown')  # robot 1, 2, ...
OBJECT_COLOUR = 'tab:blue'
OBSTACLE_COLOUR = 'tab:red'
GOAL_COLOUR = 'darkgreen'
REACH_ALPHA = 0.3
FIGURE_SIZE_IN = (9.0, 7.0)   # at DPI: 900 x 700 px
DPI = 100


class ReachMask(NamedTuple):
    """Where one robot reaches: `mask[i, j]` is True at (xs[j], ys[i])."""

    xs: np.ndarray
    ys: np.ndarray
    mask: np.ndarray


def compute_reach_masks(scenario: Scenario, resolution: float = 0.02) -> list[ReachMask]:
    """Each robot's reachable region over the table, on a grid of `resolution` metres."""
    # Imported here so that drawing alone (e.g. in run reports) needs no PyBullet world.
    from poke_sim_bridge.reachability import reachable_mask

    t = scenario.table
    xs = np.arange(t.x_min, t.x_max + resolution / 2, resolution)
    ys = np.arange(t.y_min, t.y_max + resolution / 2, resolution)
    return [ReachMask(xs, ys, reachable_mask(scenario, i, xs, ys))
            for i in range(len(scenario.robots))]


def draw_scenario(ax: Axes, scenario: Scenario,
                  reach_masks: Sequence[ReachMask] | None = None) -> None:
    """Draw the scenario's geometry in metres onto `ax` (equal aspect).

    Every drawn element carries a legend label, so a caller that adds its own labelled
    artists gets one complete `ax.legend()`. `reach_masks[i]` belongs to robot i.
    """
    t = scenario.table
    ax.add_patch(Rectangle((t.x_min, t.y_min), t.x_max - t.x_min, t.y_max - t.y_min,
                           facecolor='#f4ecdc', edgecolor='#8b6d3f', linewidth=1.5, zorder=0,
                           label=f'table (friction {t.friction:g})'))

    for i, rm in enumerate(reach_masks or ()):
        colour = ROBOT_COLOURS[i % len(ROBOT_COLOURS)]
        if rm.mask.any():
            ax.contourf(rm.xs, rm.ys, rm.mask.astype(float), levels=[0.5, 1.5],
                        colors=[colour], alpha=REACH_ALPHA, zorder=1)
        # contourf output is not picked up by legend(): an empty labelled fill stands in.
        ax.fill([], [], color=colour, alpha=REACH_ALPHA,
                label=f'{scenario.robots[i].name} reachable region')

    for i, box in enumerate(scenario.obstacles):
        ax.add_patch(Polygon(box.corners(), closed=True, facecolor=OBSTACLE_COLOUR,
                             edgecolor='darkred', alpha=0.85, zorder=3,
                             label='obstacle' if i == 0 else None))

    if scenario.divider is not None:
        d = scenario.divider
        walls = [box for box in d.boxes(t) if box.base_z == 0.0]
        lintels = [box for box in d.boxes(t) if box.base_z > 0.0]
        for i, box in enumerate(walls):
            ax.add_patch(Polygon(box.corners(), closed=True, facecolor=OBSTACLE_COLOUR,
                                 edgecolor='darkred', alpha=0.85, zorder=3,
                                 label=f'divider (height {d.height:g} m)' if i == 0 else None))
        for box in lintels:
            ax.add_patch(Polygon(box.corners(), closed=True, facecolor='white',
                                 edgecolor='darkred', hatch='////', zorder=3,
                                 label=f'tunnel under lintel ({d.tunnel_width:g} m wide, '
                                       f'{d.tunnel_height:g} m high)'))

    gx, gy = scenario.goal.position
    ax.add_patch(Circle((gx, gy), scenario.goal.tolerance, facecolor=GOAL_COLOUR, alpha=0.5,
                        edgecolor='black', linewidth=1.5, linestyle='--', zorder=4,
                        label=f'goal region (radius {scenario.goal.tolerance:g} m)'))
    ax.plot([gx], [gy], marker='x', color='black', markersize=7, zorder=4)

    obj = scenario.object
    ax.add_patch(Polygon(obj.footprint(), closed=True, facecolor=OBJECT_COLOUR, alpha=0.8,
                         edgecolor='navy', zorder=5,
                         label='object start ({:g} x {:g} x {:g} m)'.format(*obj.size)))
    _heading_arrow(ax, (obj.start.x, obj.start.y), obj.start.yaw, 0.6 * obj.size[0], 'navy')

    for i, robot in enumerate(scenario.robots):
        colour = ROBOT_COLOURS[i % len(ROBOT_COLOURS)]
        x, y, yaw = robot.base
        ax.plot([x], [y], marker='s', markersize=11, color=colour, markeredgecolor='black',
                linestyle='none', zorder=6, label=f'{robot.name} base')
        _heading_arrow(ax, (x, y), yaw, 0.12, 'black')
        ax.annotate(robot.name, (x, y), xytext=(0, -16), textcoords='offset points',
                    ha='center', va='top', fontsize=9)

    margin = 0.1
    xs = [t.x_min, t.x_max] + [r.base[0] for r in scenario.robots]
    ys = [t.y_min, t.y_max] + [r.base[1] for r in scenario.robots]
    ax.update_datalim([(min(xs) - margin, min(ys) - margin), (max(xs) + margin, max(ys) + margin)])
    ax.margins(0.0)
    ax.autoscale_view()
    # 'datalim' widens the limits instead of shrinking the box, which keeps the constrained
    # layout of `scene_figure` (title, legend) stable.
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.grid(True, linewidth=0.4, alpha=0.5)


def _heading_arrow(ax: Axes, origin: tuple[float, float], yaw: float, length: float,
                   colour: str) -> None:
    tip = (origin[0] + length * math.cos(yaw), origin[1] + length * math.sin(yaw))
    ax.annotate('', xy=tip, xytext=origin, zorder=7,
                arrowprops={'arrowstyle': '-|>', 'color': colour, 'linewidth': 1.5})


def scene_figure(scenario: Scenario, reach_masks: Sequence[ReachMask] | None = None) -> Figure:
    """A 900 x 700 px figure of one scenario with title and legend (no pyplot state)."""
    fig = Figure(figsize=FIGURE_SIZE_IN, dpi=DPI, layout='constrained')
    ax = fig.add_subplot()
    draw_scenario(ax, scenario, reach_masks)
    ax.set_title('\n'.join(textwrap.wrap(f'{scenario.name}: {scenario.description}', 90)))
    fig.legend(*ax.get_legend_handles_labels(), loc='outside lower center', ncol=3,
               fontsize=9, frameon=False)
    return fig


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: write one PNG per scenario into --out."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', type=Path, default=Path('docs/scenarios'),
                        help='output directory (default: docs/scenarios)')
    parser.add_argument('--scenarios', default=None,
                        help='comma-separated names or paths (default: every s<N>.yaml)')
    parser.add_argument('--resolution', type=float, default=0.02,
                        help='reachability grid step in metres (default: 0.02)')
    parser.add_argument('--no-reach', action='store_true',
                        help='skip the reachable regions (no PyBullet needed, instant)')
    args = parser.parse_args(argv)
    if args.resolution <= 0:
        parser.error('--resolution must be positive')
    try:
        names = args.scenarios.split(',') if args.scenarios else scenario_names()
        scenarios = [load_scenario(name.strip()) for name in names]
    except ScenarioError as exc:
        parser.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    for scenario in scenarios:
        masks = None if args.no_reach else compute_reach_masks(scenario, args.resolution)
        path = args.out / f'{scenario.name}.png'
        scene_figure(scenario, masks).savefig(path)
        print(path)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
