"""The table benchmark's figures: task time with error bars, success rate and executed pokes,
planners side by side per scenario, the paper's numbers as black markers beside our bars.

Drawn with matplotlib's Figure (Agg, no display needed) into PNG files.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from poke_planner.tools.planner_benchmark import (
    PAPER_POKES, PAPER_SUCCESS, PAPER_TASK_TIME, PAPER_TASK_TIME_STD, paper_number,
)
from poke_planner.tools.table_report import Cells, Spread, average_success, label

Value = Callable[[str, str], Spread | None]
"""(planner, group) -> (height, error), None for no bar or marker."""

AVERAGE = 'mean'
"""The success figure's last group: the rate averaged over the scenarios."""


def save_figures(cells: Cells, planners: Sequence[str], scenarios: Sequence[str],
                 directory: Path, subtitle: str) -> list[Path]:
    """table_task_time.png, table_success.png and table_pokes.png in `directory`."""
    directory.mkdir(parents=True, exist_ok=True)

    def ours(attribute: str) -> Value:
        def value(planner: str, scenario: str) -> Spread | None:
            cell = cells.get((planner, scenario))
            return None if cell is None else getattr(cell, attribute)
        return value

    def paper_time(planner: str, scenario: str) -> Spread | None:
        mean = paper_number(PAPER_TASK_TIME, planner, scenario)
        std = paper_number(PAPER_TASK_TIME_STD, planner, scenario)
        return None if mean is None else (mean, std or 0.0)

    def paper_pokes(planner: str, scenario: str) -> Spread | None:
        mean = paper_number(PAPER_POKES, planner, scenario)
        return None if mean is None else (mean, 0.0)

    def success(planner: str, group: str) -> Spread | None:
        if group == AVERAGE:
            return average_success(cells, planner, scenarios)
        cell = cells.get((planner, group))
        return None if cell is None else (cell.success_rate, 0.0)

    def paper_success(planner: str, group: str) -> Spread | None:
        return PAPER_SUCCESS.get(planner) if group == AVERAGE else None

    figures = (
        ('table_task_time', 'task time (s)', 'Task time: mean and stddev of the successes',
         scenarios, ours('task_time'), paper_time),
        ('table_success', 'success rate',
         'Success rate (mean: over the scenarios run; the paper\'s over S1-S6)',
         [*scenarios, AVERAGE], success, paper_success),
        ('table_pokes', 'executed pokes', 'Executed pokes: mean and stddev of the successes',
         scenarios, ours('pokes'), paper_pokes),
    )
    paths = []
    for name, ylabel, title, groups, value, paper in figures:
        figure = Figure(figsize=(max(6.4, 2.0 + 1.3 * len(groups)), 4.2))
        axes = figure.subplots()
        _grouped_bars(axes, planners, groups, value, paper)
        axes.set_ylabel(ylabel)
        axes.set_title(f'{title}\n{subtitle}', fontsize=9)
        figure.tight_layout()
        path = directory / f'{name}.png'
        figure.savefig(path, dpi=110)
        paths.append(path)
    return paths


def _grouped_bars(axes: Axes, planners: Sequence[str], groups: Sequence[str], value: Value,
                  paper: Value) -> None:
    """One bar per planner in each group (with its error bar), the paper's value as a black
    marker (with its stddev) beside it."""
    width = 0.8 / max(1, len(planners))
    marked = False
    for k, planner in enumerate(planners):
        offset = (k - (len(planners) - 1) / 2.0) * width
        xs, heights, errors = [], [], []
        for g, group in enumerate(groups):
            bar = value(planner, group)
            if bar is not None:
                xs.append(g + offset)
                heights.append(bar[0])
                errors.append(bar[1])
            mark = paper(planner, group)
            if mark is not None:
                axes.errorbar(g + offset + width * 0.3, mark[0], yerr=mark[1], fmt='D',
                              color='black', markersize=4, capsize=2,
                              label=None if marked else 'paper')
                marked = True
        axes.bar(xs, heights, width * 0.9, yerr=errors, capsize=3, label=planner)
    axes.set_xticks(range(len(groups)), [label(g) for g in groups])
    axes.set_ylim(bottom=0.0)
    axes.grid(axis='y', alpha=0.3)
    axes.legend(fontsize=8)
