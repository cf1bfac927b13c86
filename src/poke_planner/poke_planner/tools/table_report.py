"""The table benchmark's results as the paper reports them: Table I (task time, mean (stddev),
and success) and Table II (executed pokes), ours beside the paper's, and failures by cause.

Task time and pokes are over a cell's successful trials, as in the paper; success is per
scenario, and averaged over the scenarios run with its standard deviation across them (the
paper averages over S1-S6). The paper's numbers are SPEC §8's (`planner_benchmark`), and
`paper_pattern` checks the comparison the paper draws from them against ours.
"""
from __future__ import annotations

import enum
import math
import statistics
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from poke_planner.tools.closed_loop import TrialFailure
from poke_planner.tools.planner_benchmark import (
    PAPER_POKES, PAPER_SUCCESS, PAPER_TASK_TIME, PAPER_TASK_TIME_STD, paper_number, paper_value,
)
from poke_planner.tools.table_trial import ESTIMATED_POKES, TableTrial

Spread = tuple[float, float]
"""(mean, standard deviation); the deviation is 0 for a single value."""


@dataclass(frozen=True)
class Cell:
    """The trials of one planner in one scenario, summarised."""

    trials: int
    successes: int
    task_time: Spread | None  # over the successes; None without any
    pokes: Spread | None
    failures: Counter[TrialFailure]
    initial_planning: float | None = None  # median wall time (s) of the first plan request

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials


Cells = dict[tuple[str, str], Cell]
"""Cells by (planner, scenario); a pair without trials has none."""


def spread(values: Sequence[float]) -> Spread | None:
    """Mean and sample standard deviation of `values` (None if there are none)."""
    if not values:
        return None
    return statistics.mean(values), statistics.stdev(values) if len(values) > 1 else 0.0


def summarize(trials: Sequence[TableTrial], columns: Mapping[str, str] | None = None) -> Cells:
    """Every (planner, column) pair with trials, summarised; a scenario's column is its name
    unless `columns` maps it to another (the generated scenarios pooled in one)."""
    columns = columns or {}
    groups: dict[tuple[str, str], list[TableTrial]] = {}
    for trial in trials:
        column = columns.get(trial.scenario, trial.scenario)
        groups.setdefault((trial.planner, column), []).append(trial)
    cells = {}
    for key, group in groups.items():
        good = [t for t in group if t.succeeded]
        first = [t.initial_planning_s for t in group if math.isfinite(t.initial_planning_s)]
        cells[key] = Cell(len(group), len(good), spread([t.task_time_s for t in good]),
                          spread([t.pokes for t in good]),
                          Counter(t.failure_cause for t in group if not t.succeeded),
                          statistics.median(first) if first else None)
    return cells


def average_success(cells: Cells, planner: str, scenarios: Sequence[str]) -> Spread | None:
    """The planner's success rate averaged over the scenarios it ran, with its spread."""
    return spread([cells[planner, s].success_rate for s in scenarios if (planner, s) in cells])


def label(scenario: str) -> str:
    """The paper's name of a scenario ('S3' for 's3'); other names as they are."""
    return scenario.upper() if scenario[:1] == 's' and scenario[1:].isdigit() else scenario


def _text(value: Spread | None, digits: int = 2) -> str:
    return '-' if value is None else f'{value[0]:.{digits}f} ({value[1]:.{digits}f})'


def _paper_spread(planner: str, scenario: str) -> str:
    """The paper's mean (stddev) task time of a cell, 'N/A' where it has the planner fail,
    '-' where it has no number."""
    mean = paper_number(PAPER_TASK_TIME, planner, scenario)
    if mean is None:
        return paper_value(PAPER_TASK_TIME, planner, scenario)
    std = paper_number(PAPER_TASK_TIME_STD, planner, scenario)
    return f'{mean:.2f}' if std is None else _text((mean, std))


def table_one(cells: Cells, planners: Sequence[str], scenarios: Sequence[str]) -> str:
    """Table I: mean (stddev) task time per planner and scenario and the averaged success,
    a row of ours and a row of the paper's per planner."""
    header = ' | '.join(label(s) for s in scenarios)
    lines = [f'| planner | | {header} | success (mean over scenarios) |',
             '|---|---|' + '---|' * len(scenarios) + '---|']
    for planner in planners:
        times = ' | '.join(_text(cells[planner, s].task_time) if (planner, s) in cells else '-'
                           for s in scenarios)
        lines.append(f'| {planner} | ours | {times} | '
                     f'{_text(average_success(cells, planner, scenarios))} |')
        paper = ' | '.join(_paper_spread(planner, s) for s in scenarios)
        success = PAPER_SUCCESS.get(planner)
        lines.append(f'| {planner} | paper | {paper} | '
                     + ('-' if success is None else f'{_text(success)} (S1-S6)') + ' |')
    return '\n'.join(lines)


def success_table(cells: Cells, planners: Sequence[str], scenarios: Sequence[str]) -> str:
    """Success rate per planner and scenario (successes/trials)."""
    lines = ['| planner | ' + ' | '.join(label(s) for s in scenarios) + ' |',
             '|---|' + '---|' * len(scenarios)]
    for planner in planners:
        row = [f'{c.success_rate:.2f} ({c.successes}/{c.trials})'
               if (c := cells.get((planner, s))) else '-' for s in scenarios]
        lines.append(f'| {planner} | ' + ' | '.join(row) + ' |')
    return '\n'.join(lines)


def table_two(cells: Cells, planners: Sequence[str], scenarios: Sequence[str]) -> str:
    """Table II: executed pokes, mean (stddev) over the successes, and the paper's mean."""
    lines = ['| planner | | ' + ' | '.join(label(s) for s in scenarios) + ' |',
             '|---|---|' + '---|' * len(scenarios)]
    for planner in planners:
        ours = ' | '.join(_text(cells[planner, s].pokes) if (planner, s) in cells else '-'
                          for s in scenarios)
        lines.append(f'| {planner} | ours | {ours} |')
        paper = ' | '.join(paper_value(PAPER_POKES, planner, s) for s in scenarios)
        lines.append(f'| {planner} | paper | {paper} |')
    return '\n'.join(lines)


def initial_planning_table(cells: Cells, planners: Sequence[str],
                           scenarios: Sequence[str]) -> str:
    """Median wall time (s) of each trial's first plan request (the planner benchmark's
    quantity, here for the object as the executor first models it), per planner and scenario."""
    lines = ['| planner | ' + ' | '.join(label(s) for s in scenarios) + ' |',
             '|---|' + '---|' * len(scenarios)]
    for planner in planners:
        row = ['-' if (c := cells.get((planner, s))) is None or c.initial_planning is None
               else f'{c.initial_planning:.2f}' for s in scenarios]
        lines.append(f'| {planner} | ' + ' | '.join(row) + ' |')
    return '\n'.join(lines)


def estimation_table(trials: Sequence[TableTrial], planners: Sequence[str]) -> str | None:
    """Median and p90 relative error of the friction estimate after 1..ESTIMATED_POKES
    executed pokes, per planner over every trial that got that far, against the run's drawn
    friction and against the mean friction those pokes met (the draw times the friction
    field); None if no trial estimated."""
    lines = ['| planner | after pokes | trials | median error vs run draw | p90 | '
             'median error vs friction met | p90 |', '|---|---|---|---|---|---|---|']
    for planner in planners:
        for k in range(1, ESTIMATED_POKES + 1):
            pairs = [(t.friction, *t.friction_after(k)) for t in trials
                     if t.planner == planner and math.isfinite(t.friction_after(k)[0])]
            if pairs:
                drawn = [abs(estimate / draw - 1.0) for draw, estimate, _ in pairs]
                met = [abs(estimate / mean - 1.0) for _, estimate, mean in pairs]
                lines.append(f'| {planner} | {k} | {len(pairs)} | {error_spread(drawn)} | '
                             f'{error_spread(met)} |')
    return '\n'.join(lines) if len(lines) > 2 else None


def error_spread(errors: Sequence[float]) -> str:
    """'median | p90' of relative errors ('- | -' for none), for Markdown table cells."""
    if not errors:
        return '- | -'
    return f'{statistics.median(errors):.3f} | {float(np.percentile(errors, 90)):.3f}'


def failure_lines(cells: Cells, planners: Sequence[str], scenarios: Sequence[str]) -> list[str]:
    """'- planner, scenario: CAUSE n, ...' for every cell with failures."""
    lines = []
    for planner in planners:
        for scenario in scenarios:
            cell = cells.get((planner, scenario))
            if cell is not None and cell.failures:
                causes = ', '.join(f'{cause.value} {n}'
                                   for cause, n in sorted(cell.failures.items()))
                lines.append(f'- {planner}, {label(scenario)}: {causes}')
    return lines


PAPER_SCENARIOS = ('s1', 's2', 's3', 's4', 's5', 's6')
POKING = ('pokerrt', 'pokerrt_star', 'informed_pokerrt')
"""The poking planners the paper's pattern is about: its PokeRRT and PokeRRT* and ours (the
low-impulse variants fail in S5 and S6 in the paper as well)."""
PAPER_FAILURES = {'push': ('s5', 's6'), 'pick_and_place': ('s4', 's6')}
"""The baselines' scenarios with N/A in the paper's Table I: no trial succeeded there."""


class Verdict(enum.Enum):
    """What our trials say of one of the paper's claims."""

    HOLDS = 'holds'
    DOES_NOT_HOLD = 'does not hold'
    NOT_RUN = 'not run'  # a cell the claim needs has no trials


@dataclass(frozen=True)
class PatternCheck:
    """One of the paper's claims, our verdict and the figures it rests on."""

    claim: str
    verdict: Verdict
    evidence: str

    def line(self) -> str:
        """The check as a Markdown list item."""
        return f'- {self.claim}: {self.verdict.value} ({self.evidence})'


def _check(claim: str, cells: Cells, planners: Sequence[str], scenarios: Sequence[str],
           holds_in: Callable[[str], bool], describe: Callable[[str], str]) -> PatternCheck:
    """The claim checked scenario by scenario: `holds_in(scenario)` and `describe(scenario)`
    over cells that all exist, else NOT_RUN naming the scenarios missing."""
    missing = [s for s in scenarios if any((p, s) not in cells for p in planners)]
    if missing:
        return PatternCheck(claim, Verdict.NOT_RUN,
                            'no trials in ' + ', '.join(label(s) for s in missing))
    verdict = Verdict.HOLDS if all(holds_in(s) for s in scenarios) else Verdict.DOES_NOT_HOLD
    return PatternCheck(claim, verdict, ', '.join(describe(s) for s in scenarios))


def paper_pattern(cells: Cells) -> list[PatternCheck]:
    """The paper's comparison checked on our cells, for the planners that ran in S1-S6: poking
    succeeds in all six scenarios; pushing fails in S5 and S6 and pick-and-place in S4 and
    S6 (and each succeeds in the others); poking's task time is below pushing's in every
    scenario. A planner succeeds in a scenario if any of its trials there does (the paper
    gives a number), and fails if none does (its N/A); pushing has no task time where it
    fails, and poking is below it there."""
    ran = {planner for planner, scenario in cells if scenario in PAPER_SCENARIOS}

    def successes(planner: str, scenario: str) -> str:
        cell = cells[planner, scenario]
        return f'{label(scenario)} {cell.successes}/{cell.trials}'

    checks = []
    for planner in (p for p in POKING if p in ran):
        checks.append(_check(
            f'{planner} succeeds in all six', cells, [planner], PAPER_SCENARIOS,
            lambda s, p=planner: cells[p, s].successes > 0,
            lambda s, p=planner: successes(p, s)))
    for baseline, failing in PAPER_FAILURES.items():
        if baseline in ran:
            others = [s for s in PAPER_SCENARIOS if s not in failing]
            checks.append(_check(
                f"{baseline} fails in {' and '.join(map(label, failing))} and succeeds in "
                f"{', '.join(map(label, others))}", cells, [baseline], PAPER_SCENARIOS,
                lambda s, b=baseline, f=failing: (cells[b, s].successes > 0) != (s in f),
                lambda s, b=baseline: successes(b, s)))
    if 'push' in ran:
        for planner in (p for p in POKING if p in ran):
            checks.append(_check(
                f"{planner}'s task time is below push's in every scenario", cells,
                [planner, 'push'], PAPER_SCENARIOS,
                lambda s, p=planner: _below(cells[p, s].task_time, cells['push', s].task_time),
                lambda s, p=planner: f'{label(s)} {_mean(cells[p, s].task_time)} against '
                                     f"{_mean(cells['push', s].task_time)}"))
    return checks


def _below(poking: Spread | None, pushing: Spread | None) -> bool:
    """Whether poking's mean task time is below pushing's, a failed cell having none."""
    return poking is not None and (pushing is None or poking[0] < pushing[0])


def _mean(value: Spread | None) -> str:
    return 'none' if value is None else f'{value[0]:.1f} s'
