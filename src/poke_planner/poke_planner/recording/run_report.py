"""Report of one recorded run: a picture and a printed summary.

    python -m poke_planner.recording.run_report BAG_DIR [--scenario s3] [--out picture.png]
    run_report BAG_DIR ...                      (the same, as an installed console script)

reads a bag written by `recorder_node` (rosbags AnyReader; messages decoded with the ROS 2
Jazzy typestore) and prints where it came from (the project's version and the recording's
start, from the bag's metadata: `run_metadata`), the outcome from the last
/poke_executor/status (state, reason, pokes, replans, planning, execution and task time =
planning + execution, final position and yaw errors), the same per poke, and the message
count of every topic. Its picture shows, on top of the scenario (table, obstacles, goal
region, start), the planning graph of each plan (light grey), every planned path (the first
solid, replans dashed), the goal actually sent, the executed object path (thick), where
replanning started and the final object pose; beside it, per poke of the last goal, the
position and yaw error against the plan (with the executor's replanning limits, from its
stored parameters) and the time spent planning before the poke and executing it.

- The picture goes to `--out`, by default `<BAG_DIR>.png` next to the bag directory (the bag
  directory itself stays a plain rosbag2 bag).
- The scenario is `--scenario` (a name like 's3' or a path) if given, else the one the bag
  stores. A bag of an older recorder stores none: its scenario is read from the bag
  directory's name `<timestamp>-<scenario>`, e.g. `20250101-120000-s3` (the timestamp is
  digits with '-', '_' or 'T' between them, the scenario the part after the last '-'), and
  the report says so.
- A plan is the interval from one PLANNING or REPLANNING executor status to the next (the
  whole bag if there is none); its graph is the last /poke_planner/graph of that interval,
  and the graph's edges are the point pairs of its LINE_LIST markers. The last goal's
  statuses are those after the last terminal status before the final one; a poke's values
  are those of the first of them that counts it.
Bad input (no such directory, not a bag, a damaged bag, an unknown or invalid scenario) ends
with a one-line message and exit code 2.
"""
from __future__ import annotations

import argparse
import bisect
import math
import re
import struct
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from matplotlib.ticker import MaxNLocator
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.serde import SerdeError

from poke_interfaces_py import names
from poke_interfaces_py.conversions import (
    diagnostic_to_status, float_value, int_value, path_to_poses, pose_stamped_to_planar_pose,
)
from poke_interfaces_py.domain import ExecutorState, PlanarPose, Status, quaternion_yaw
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, load_scenario
from poke_interfaces_py.validation import ContractError
from poke_planner.recording.bag_writer import TYPESTORE
from poke_planner.recording.run_metadata import (
    SCENARIO_KEY, MetadataError, RunMetadata, read_custom_data,
)
from poke_planner.recording.topics import TOPIC_TYPES, message_type_name
from poke_sim_bridge.scene_pictures import DPI, FIGURE_SIZE_IN, draw_scenario

LINE_LIST = 5   # visualization_msgs/Marker.LINE_LIST
MARKER_ADD = 0  # visualization_msgs/Marker.ADD
GRAPH_COLOUR = 'silver'
PLAN_COLOURS = ('tab:purple', 'tab:orange', 'tab:cyan', 'tab:olive', 'tab:pink', 'tab:brown')
EXECUTED_COLOUR = 'navy'
REPLAN_COLOUR = 'crimson'
POSITION_COLOUR, YAW_COLOUR = 'tab:blue', 'tab:green'
PLANNING_COLOUR, EXECUTION_COLOUR = 'tab:orange', EXECUTED_COLOUR
PANEL_WIDTH_IN = 4.5
"""Width of the per-poke panels beside the top view."""
LEGEND_ROOM = 1.5
"""A per-poke panel's height over its highest value, so that its legend hides no data."""
REPLAN_LIMITS = ('replan_position_m', 'replan_yaw_deg')
"""The executor's parameters that say how far off the plan a poke may leave the object."""
_BAG_NAME = re.compile(r'\d[\d_T-]*-(?P<scenario>[A-Za-z][\w.]*)')
_PLAN_STARTS = (ExecutorState.PLANNING.value, ExecutorState.REPLANNING.value)
_TERMINAL = tuple(state.value for state in ExecutorState if state.is_terminal)
_DECODED_TOPICS = (names.GOAL_TOPIC, names.OBJECT_POSE_TOPIC, names.PLANNER_PATH_TOPIC,
                   names.PLANNER_GRAPH_TOPIC, names.EXECUTOR_STATUS_TOPIC)

Segment = tuple[tuple[float, float], tuple[float, float]]


class RunReportError(ValueError):
    """The input cannot be reported on; the text says why, in one sentence."""


@dataclass(frozen=True)
class RunOutcome:
    """The values of the last /poke_executor/status of a run."""

    state: str
    reason: str
    pokes_executed: int
    replans: int
    planning_time_s: float
    execution_time_s: float
    position_error_m: float
    yaw_error_rad: float

    @property
    def task_time_s(self) -> float:
        """Planning + execution time (replanning is counted in planning time)."""
        return self.planning_time_s + self.execution_time_s


@dataclass(frozen=True)
class PokeRecord:
    """One executed poke of the last goal, from the first executor status that counts it."""

    number: int
    position_error_m: float
    yaw_error_rad: float
    planning_time_s: float
    """Planning and replanning since the previous poke (for poke 1: the first plan)."""
    execution_time_s: float
    replanned: bool
    """The executor replanned after this poke (it left the object off the plan, or the arm
    refused the next one)."""


@dataclass(frozen=True)
class RunRecord:
    """What a report needs from one bag, decoded; times are receive times in ns."""

    bag_dir: Path
    topic_counts: dict[str, int]
    goal: PlanarPose | None
    object_poses: tuple[tuple[int, PlanarPose], ...]
    plans: tuple[tuple[PlanarPose, ...], ...]
    graphs: tuple[tuple[Segment, ...], ...]
    replan_poses: tuple[PlanarPose, ...]
    outcome: RunOutcome | None
    pokes: tuple[PokeRecord, ...]
    metadata: RunMetadata

    @property
    def final_pose(self) -> PlanarPose | None:
        return self.object_poses[-1][1] if self.object_poses else None


def read_run(bag_dir: str | Path) -> RunRecord:
    """Decode the essentials of the run recorded in `bag_dir`; RunReportError if unreadable."""
    bag_dir = Path(bag_dir)
    if not bag_dir.exists():
        raise RunReportError(f'{bag_dir} does not exist')
    if not bag_dir.is_dir():
        raise RunReportError(f'{bag_dir} is not a directory (expected a rosbag2 bag directory)')
    if not (bag_dir / 'metadata.yaml').is_file():
        raise RunReportError(f'{bag_dir} has no metadata.yaml: not a rosbag2 bag, or a '
                             'recording that was never closed')
    messages: dict[str, list[tuple[int, object]]] = {topic: [] for topic in _DECODED_TOPICS}
    try:
        with AnyReader([bag_dir], default_typestore=TYPESTORE) as reader:
            counts = {topic: info.msgcount for topic, info in reader.topics.items()}
            wanted = [c for c in reader.connections if c.topic in messages
                      and c.msgtype == message_type_name(TOPIC_TYPES[c.topic])]
            # An empty connection list would mean "all connections" to AnyReader.
            for connection, timestamp, raw in reader.messages(wanted) if wanted else ():
                messages[connection.topic].append(
                    (timestamp, TYPESTORE.deserialize_cdr(raw, connection.msgtype)))
    except (AnyReaderError, SerdeError, OSError, ValueError, OverflowError, struct.error) as exc:
        # Beyond AnyReaderError and SerdeError, what rosbags' MCAP reader raises on damaged
        # bytes (a bad string, length or record).
        raise RunReportError(f'{bag_dir} is not a readable rosbag2 bag: {exc}') from None
    try:
        metadata = RunMetadata.from_custom_data(read_custom_data(bag_dir))
        return _decode(bag_dir, counts, messages, metadata)
    except (ContractError, MetadataError) as exc:
        raise RunReportError(f'{bag_dir}: {exc}') from None


def _decode(bag_dir: Path, counts: dict[str, int], messages: dict[str, list[tuple[int, object]]],
            metadata: RunMetadata) -> RunRecord:
    poses = tuple((t, pose_stamped_to_planar_pose(m))
                  for t, m in messages[names.OBJECT_POSE_TOPIC])
    goals = messages[names.GOAL_TOPIC]
    executor = [(t, diagnostic_to_status(m)) for t, m in messages[names.EXECUTOR_STATUS_TOPIC]]
    plan_starts = [t for t, status in executor if status.message in _PLAN_STARTS]
    return RunRecord(
        bag_dir=bag_dir, topic_counts=counts,
        goal=pose_stamped_to_planar_pose(goals[-1][1]) if goals else None,
        object_poses=poses,
        plans=tuple(path_to_poses(m) for _, m in messages[names.PLANNER_PATH_TOPIC]),
        graphs=_graph_per_plan(messages[names.PLANNER_GRAPH_TOPIC], plan_starts),
        replan_poses=tuple(pose for t, status in executor
                           if status.message == ExecutorState.REPLANNING.value
                           and (pose := _pose_at(poses, t)) is not None),
        outcome=_outcome(executor[-1][1]) if executor else None,
        pokes=_pokes(_last_goal([status for _, status in executor])), metadata=metadata)


def _last_goal(statuses: list[Status]) -> list[Status]:
    """The statuses of the bag's last goal: those after the last terminal one before the end."""
    start = max((k + 1 for k, status in enumerate(statuses[:-1])
                 if status.message in _TERMINAL), default=0)
    return statuses[start:]


def _pokes(statuses: list[Status]) -> tuple[PokeRecord, ...]:
    """One record per poke, from the first status that counts it; its times are the growth of
    the goal's planning and execution times since the poke before."""
    pokes: list[PokeRecord] = []
    planning = execution = 0.0
    for status in statuses:
        number = int_value(status, 'pokes_executed')
        replanning = status.message == ExecutorState.REPLANNING.value
        if pokes and number == pokes[-1].number and replanning:  # the next poke was refused
            pokes[-1] = replace(pokes[-1], replanned=True)
        elif number > (pokes[-1].number if pokes else 0):
            total_planning = float_value(status, 'planning_time_s')
            total_execution = float_value(status, 'execution_time_s')
            pokes.append(PokeRecord(
                number=number, position_error_m=float_value(status, 'position_error_m'),
                yaw_error_rad=float_value(status, 'yaw_error_rad'),
                planning_time_s=total_planning - planning,
                execution_time_s=total_execution - execution, replanned=replanning))
            planning, execution = total_planning, total_execution
    return tuple(pokes)


def _graph_per_plan(graphs: list[tuple[int, object]],
                    plan_starts: list[int]) -> tuple[tuple[Segment, ...], ...]:
    last_of_plan: dict[int, object] = {}
    for t, marker_array in graphs:
        last_of_plan[bisect.bisect_right(plan_starts, t)] = marker_array
    return tuple(_edges(last_of_plan[k]) for k in sorted(last_of_plan))


def _edges(marker_array: object) -> tuple[Segment, ...]:
    """Point pairs of the LINE_LIST markers, moved by each marker's planar pose."""
    edges: list[Segment] = []
    for marker in marker_array.markers:
        if marker.type != LINE_LIST or marker.action != MARKER_ADD:
            continue
        p, q = marker.pose.position, marker.pose.orientation
        yaw = quaternion_yaw(q.x, q.y, q.z, q.w)  # 0 for RViz's "unset" (0, 0, 0, 0) too
        c, s = math.cos(yaw), math.sin(yaw)
        points = [(p.x + c * pt.x - s * pt.y, p.y + s * pt.x + c * pt.y) for pt in marker.points]
        edges += zip(points[0::2], points[1::2])
    return tuple(edges)


def _pose_at(poses: Sequence[tuple[int, PlanarPose]], t: int) -> PlanarPose | None:
    """The latest pose received at or before `t` (the first one if all are later)."""
    if not poses:
        return None
    k = bisect.bisect_right([stamp for stamp, _ in poses], t)
    return poses[max(k - 1, 0)][1]


def _outcome(status: Status) -> RunOutcome:
    return RunOutcome(
        state=status.message, reason=status.values.get('reason', ''),
        pokes_executed=int_value(status, 'pokes_executed'), replans=int_value(status, 'replans'),
        planning_time_s=float_value(status, 'planning_time_s'),
        execution_time_s=float_value(status, 'execution_time_s'),
        position_error_m=float_value(status, 'position_error_m'),
        yaw_error_rad=float_value(status, 'yaw_error_rad'))


def summary_lines(record: RunRecord) -> list[str]:
    """The run summary as printable lines: where the bag came from, outcome, times, errors,
    the same per poke, then topic counts."""
    lines = [f'bag: {record.bag_dir}']
    m = record.metadata
    if m.version or m.recording_started:
        lines.append(f'recorded: {m.recording_started or "(start time unknown)"} by '
                     f'poke_planner {m.version_text() or "(version unknown)"}')
    if m.parameters:
        lines.append(f'parameters stored: {", ".join(sorted(m.parameters))}')
    o = record.outcome
    if o is None:
        lines.append(f'outcome: unknown (no {names.EXECUTOR_STATUS_TOPIC} in the bag)')
    else:
        lines += [
            f'outcome: {o.state} ({o.reason})' if o.reason else f'outcome: {o.state}',
            f'pokes executed: {o.pokes_executed}',
            f'replans: {o.replans}',
            f'planning time: {o.planning_time_s:.3f} s',
            f'execution time: {o.execution_time_s:.3f} s',
            f'task time: {o.task_time_s:.3f} s (planning + execution)',
            f'position error: {o.position_error_m:.4f} m',
            f'yaw error: {o.yaw_error_rad:.4f} rad',
        ]
    if record.pokes:
        lines.append('per poke of the last goal (error against the plan; planning before it, '
                     'its execution):')
        lines += [f'  poke {p.number}: {p.position_error_m:.4f} m, {p.yaw_error_rad:.4f} rad; '
                  f'{p.planning_time_s:.3f} s, {p.execution_time_s:.3f} s'
                  + (', then replanned' if p.replanned else '') for p in record.pokes]
    lines.append(f'plans: {len(record.plans)}, object poses: {len(record.object_poses)}')
    lines.append('messages per topic:')
    lines += [f'  {topic}: {n}' for topic, n in sorted(record.topic_counts.items())]
    return lines


def run_scenario(record: RunRecord, name_or_path: str | None = None) -> tuple[Scenario, str]:
    """The scenario to draw `record` on, and where it came from (for people): `name_or_path`
    if given, else the one the bag stores, else, for a bag of an older recorder that stores
    none, the one its directory's name says. RunReportError if none is found or it is
    invalid."""
    try:
        if name_or_path is not None:
            return load_scenario(name_or_path), f'as given: {name_or_path}'
        stored = record.metadata.scenario(f'{record.bag_dir} (custom_data {SCENARIO_KEY})')
        if stored is not None:
            return stored, f'stored in the bag, recorded from {record.metadata.scenario_file}'
        name = _scenario_name_of(record.bag_dir)
        return load_scenario(name), (f"the bag stores no scenario (an older recorder's bag): "
                                     f"'{name}' from its directory name")
    except ScenarioError as exc:
        raise RunReportError(str(exc)) from None


def _scenario_name_of(bag_dir: Path) -> str:
    """The scenario part of a bag directory named `<timestamp>-<scenario>`."""
    name = bag_dir.resolve().name
    match = _BAG_NAME.fullmatch(name)
    if match is None:
        raise RunReportError(f'cannot tell the scenario: the bag stores none (recorded before '
                             f"recorder_node stored it) and its name '{name}' is not "
                             "'<timestamp>-<scenario>' (e.g. 20250101-120000-s3); "
                             'pass --scenario')
    return match.group('scenario')


def draw_run(record: RunRecord, scenario: Scenario, out_path: str | Path) -> Path:
    """Draw the run on top of `scenario`, with its per-poke panels beside it, and save it as a
    PNG at `out_path`."""
    width, height = FIGURE_SIZE_IN
    fig = Figure(figsize=(width + PANEL_WIDTH_IN, height), dpi=DPI, layout='constrained')
    grid = fig.add_gridspec(2, 2, width_ratios=(width, PANEL_WIDTH_IN))
    ax = fig.add_subplot(grid[:, 0])
    draw_scenario(ax, scenario)
    for k, edges in enumerate(record.graphs):
        ax.add_collection(LineCollection(edges, colors=GRAPH_COLOUR, linewidths=0.8, zorder=2,
                                         label='planning graph' if k == 0 else None))
    for k, plan in enumerate(record.plans):
        ax.plot([p.x for p in plan], [p.y for p in plan],
                color=PLAN_COLOURS[k % len(PLAN_COLOURS)], linestyle='-' if k == 0 else '--',
                marker='o', markersize=4, linewidth=1.5, zorder=8,
                label='planned path' if k == 0 else f'replan {k}')
    if record.object_poses:
        ax.plot([p.x for _, p in record.object_poses], [p.y for _, p in record.object_poses],
                color=EXECUTED_COLOUR, linewidth=3.5, alpha=0.8, zorder=9,
                label='executed object path')
    if record.replan_poses:
        ax.plot([p.x for p in record.replan_poses], [p.y for p in record.replan_poses],
                linestyle='none', marker='X', markersize=11, color=REPLAN_COLOUR,
                markeredgecolor='black', zorder=10, label='replanning started')
    if record.goal is not None:
        ax.plot([record.goal.x], [record.goal.y], linestyle='none', marker='*', markersize=14,
                color='gold', markeredgecolor='black', zorder=10,
                label=f'goal sent on {names.GOAL_TOPIC}')
    final = record.final_pose
    if final is not None:
        ax.add_patch(Polygon(scenario.object.footprint(final), closed=True, fill=False,
                             edgecolor=EXECUTED_COLOUR, linewidth=2.0, zorder=10,
                             label='final object pose'))
    o = record.outcome
    result = ('outcome unknown' if o is None else
              f'{o.state}: {_count(o.pokes_executed, "poke")}, {_count(o.replans, "replan")}, '
              f'task time {o.task_time_s:.2f} s')
    ax.set_title('\n'.join(textwrap.wrap(f'{scenario.name} — {result}', 90)))
    fig.legend(*ax.get_legend_handles_labels(), loc='outside lower center', ncol=3,
               fontsize=9, frameon=False)
    _draw_errors(fig.add_subplot(grid[0, 1]), record)
    _draw_times(fig.add_subplot(grid[1, 1]), record)
    out_path = Path(out_path)
    fig.savefig(out_path)
    return out_path


def _draw_errors(ax: Axes, record: RunRecord) -> None:
    """Position (left axis, cm) and yaw error (right axis, degrees) after each poke, replanned
    pokes crossed. With the executor's replanning limits stored, the two axes are scaled so
    that both limits lie on one dotted line."""
    numbers = [p.number for p in record.pokes]
    position = [100.0 * p.position_error_m for p in record.pokes]
    yaw = [math.degrees(p.yaw_error_rad) for p in record.pokes]
    yaw_ax = ax.twinx()
    ax.plot(numbers, position, marker='o', color=POSITION_COLOUR, label='position')
    yaw_ax.plot(numbers, yaw, marker='s', color=YAW_COLOUR, label='yaw')
    replanned = [(p.number, y) for p, y in zip(record.pokes, position) if p.replanned]
    if replanned:
        ax.plot(*zip(*replanned), linestyle='none', marker='X', markersize=9,
                color=REPLAN_COLOUR, markeredgecolor='black', zorder=5, label='then replanned')
    limits = [record.metadata.parameter(name) for name in REPLAN_LIMITS]
    if all(isinstance(limit, float) and limit > 0.0 for limit in limits):
        position_limit, yaw_limit = 100.0 * limits[0], limits[1]
        ratios = [e / position_limit for e in position] + [e / yaw_limit for e in yaw]
        scale = LEGEND_ROOM * max([1.0, *(r for r in ratios if math.isfinite(r))])
        ax.set_ylim(0.0, scale * position_limit)
        yaw_ax.set_ylim(0.0, scale * yaw_limit)
        ax.axhline(position_limit, color='black', linestyle=':', linewidth=1.0,
                   label=f'replanning limits ({position_limit:g} cm, {yaw_limit:g}°)')
    else:
        for axis in (ax, yaw_ax):  # room above the data for the legend
            axis.set_ylim(0.0, LEGEND_ROOM * max(axis.get_ylim()[1], 1e-3))
    ax.set_title('error against the plan after each poke', fontsize=10)
    ax.set_ylabel('position error (cm)', color=POSITION_COLOUR)
    yaw_ax.set_ylabel('yaw error (°)', color=YAW_COLOUR)
    _poke_axis(ax, record)
    handles, labels = ax.get_legend_handles_labels()
    yaw_handles, yaw_labels = yaw_ax.get_legend_handles_labels()
    if record.pokes:  # on the twin axes, which are drawn over `ax`
        yaw_ax.legend(handles + yaw_handles, labels + yaw_labels, fontsize=8, ncol=2,
                      loc='upper center')


def _draw_times(ax: Axes, record: RunRecord) -> None:
    """Per poke, stacked: the planning since the poke before it, then its execution."""
    numbers = [p.number for p in record.pokes]
    planning = [p.planning_time_s for p in record.pokes]
    ax.bar(numbers, planning, color=PLANNING_COLOUR, label='planning before it')
    ax.bar(numbers, [p.execution_time_s for p in record.pokes], bottom=planning,
           color=EXECUTION_COLOUR, label='its execution')
    ax.set_title('time per poke', fontsize=10)
    ax.set_ylabel('time (s)')
    ax.set_ylim(0.0, LEGEND_ROOM * max(ax.get_ylim()[1], 1e-3))
    _poke_axis(ax, record)
    if record.pokes:
        ax.legend(fontsize=8, ncol=2, loc='upper center')


def _poke_axis(ax: Axes, record: RunRecord) -> None:
    ax.set_xlabel('poke')
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if not record.pokes:
        ax.text(0.5, 0.5, 'no poke executed', transform=ax.transAxes, ha='center',
                va='center', color='grey')


def _count(n: int, noun: str) -> str:
    return f'{n} {noun}' if n == 1 else f'{n} {noun}s'


def report(bag_dir: str | Path, out_path: str | Path | None = None,
           scenario: str | None = None) -> list[str]:
    """Read the bag in `bag_dir`, draw its picture at `out_path` (default `<BAG_DIR>.png`
    beside it) and return the summary to print; RunReportError on bad input. `scenario`
    overrides the one the bag stores (see `run_scenario`)."""
    record = read_run(bag_dir)
    drawn_on, origin = run_scenario(record, scenario)
    bag = record.bag_dir.resolve()
    out = Path(out_path) if out_path is not None else bag.with_name(bag.name + '.png')
    try:
        picture = draw_run(record, drawn_on, out)
    except OSError as exc:
        raise RunReportError(f'cannot write the picture {out}: {exc}') from None
    summary = summary_lines(record)
    return [summary[0], f'scenario: {drawn_on.name} ({origin})', *summary[1:],
            f'picture: {picture}']


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: print the summary of BAG_DIR and write its picture."""
    parser = argparse.ArgumentParser(prog='run_report', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag_dir', type=Path, metavar='BAG_DIR',
                        help='a bag directory written by recorder_node')
    parser.add_argument('--scenario', default=None,
                        help='scenario name or path (default: the one the bag stores)')
    parser.add_argument('--out', type=Path, default=None,
                        help='picture to write (default: <BAG_DIR>.png next to BAG_DIR)')
    args = parser.parse_args(argv)
    try:
        lines = report(args.bag_dir, args.out, args.scenario)
    except RunReportError as exc:
        parser.error(str(exc))
    print('\n'.join(lines))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
