"""Report of one recorded run: a top-view picture and a printed summary.

    python -m poke_planner.recording.run_report BAG_DIR [--scenario s3] [--out picture.png]
    run_report BAG_DIR ...                      (the same, as an installed console script)

reads a bag written by `recorder_node` (rosbags AnyReader; messages decoded with the ROS 2
Jazzy typestore), prints the outcome from the last /poke_executor/status (state, reason,
pokes, replans, planning, execution and task time = planning + execution, final position
and yaw errors) and the message count of every topic, and draws one picture on top of the
scenario (table, obstacles, goal region, start): the planning graph of each plan (light
grey), every planned path (the first solid, replans dashed), the goal actually sent, the
executed object path (thick), where replanning started, and the final object pose.

- The picture goes to `--out`, by default `<BAG_DIR>.png` next to the bag directory (the bag
  directory itself stays a plain rosbag2 bag).
- The scenario is `--scenario` (a name like 's3' or a path), else read from the bag
  directory's name `<timestamp>-<scenario>`, e.g. `20250101-120000-s3`: the timestamp is
  digits with '-', '_' or 'T' between them, the scenario the part after the last '-'.
- A plan is the interval from one PLANNING or REPLANNING executor status to the next (the
  whole bag if there is none); its graph is the last /poke_planner/graph of that interval,
  and the graph's edges are the point pairs of its LINE_LIST markers.
Bad input (no such directory, not a bag, unknown scenario) ends with a one-line message and
exit code 2.
"""
from __future__ import annotations

import argparse
import bisect
import math
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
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
from poke_planner.recording.topics import TOPIC_TYPES, message_type_name
from poke_sim_bridge.scene_pictures import DPI, FIGURE_SIZE_IN, draw_scenario

LINE_LIST = 5   # visualization_msgs/Marker.LINE_LIST
MARKER_ADD = 0  # visualization_msgs/Marker.ADD
GRAPH_COLOUR = 'silver'
PLAN_COLOURS = ('tab:purple', 'tab:orange', 'tab:cyan', 'tab:olive', 'tab:pink', 'tab:brown')
EXECUTED_COLOUR = 'navy'
REPLAN_COLOUR = 'crimson'
_BAG_NAME = re.compile(r'\d[\d_T-]*-(?P<scenario>[A-Za-z][\w.]*)')
_PLAN_STARTS = (ExecutorState.PLANNING.value, ExecutorState.REPLANNING.value)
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
    except (AnyReaderError, SerdeError, OSError) as exc:
        raise RunReportError(f'{bag_dir} is not a readable rosbag2 bag: {exc}') from None
    try:
        return _decode(bag_dir, counts, messages)
    except ContractError as exc:
        raise RunReportError(f'{bag_dir}: {exc}') from None


def _decode(bag_dir: Path, counts: dict[str, int],
            messages: dict[str, list[tuple[int, object]]]) -> RunRecord:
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
        outcome=_outcome(executor[-1][1]) if executor else None)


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
    """The run summary as printable lines: outcome, times, errors, then topic counts."""
    lines = [f'bag: {record.bag_dir}']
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
    lines.append(f'plans: {len(record.plans)}, object poses: {len(record.object_poses)}')
    lines.append('messages per topic:')
    lines += [f'  {topic}: {n}' for topic, n in sorted(record.topic_counts.items())]
    return lines


def scenario_name_of(bag_dir: str | Path) -> str:
    """The scenario part of a bag directory named `<timestamp>-<scenario>`."""
    name = Path(bag_dir).resolve().name
    match = _BAG_NAME.fullmatch(name)
    if match is None:
        raise RunReportError(f"cannot tell the scenario from the bag name '{name}' (expected "
                             "'<timestamp>-<scenario>', e.g. 20250101-120000-s3); "
                             'pass --scenario')
    return match.group('scenario')


def draw_run(record: RunRecord, scenario: Scenario, out_path: str | Path) -> Path:
    """Draw the run on top of `scenario` and save it as a PNG at `out_path`."""
    fig = Figure(figsize=FIGURE_SIZE_IN, dpi=DPI, layout='constrained')
    ax = fig.add_subplot()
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
    out_path = Path(out_path)
    fig.savefig(out_path)
    return out_path


def _count(n: int, noun: str) -> str:
    return f'{n} {noun}' if n == 1 else f'{n} {noun}s'


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: print the summary of BAG_DIR and write its picture."""
    parser = argparse.ArgumentParser(prog='run_report', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag_dir', type=Path, metavar='BAG_DIR',
                        help='a bag directory written by recorder_node')
    parser.add_argument('--scenario', default=None,
                        help="scenario name or path (default: from BAG_DIR's name "
                             '<timestamp>-<scenario>)')
    parser.add_argument('--out', type=Path, default=None,
                        help='picture to write (default: <BAG_DIR>.png next to BAG_DIR)')
    args = parser.parse_args(argv)
    bag_dir = args.bag_dir
    try:
        record = read_run(bag_dir)
        scenario = load_scenario(args.scenario or scenario_name_of(bag_dir))
    except (RunReportError, ScenarioError) as exc:
        parser.error(str(exc))
    print('\n'.join(summary_lines(record)))
    out = args.out or bag_dir.resolve().with_name(bag_dir.resolve().name + '.png')
    print(f'picture: {draw_run(record, scenario, out)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
