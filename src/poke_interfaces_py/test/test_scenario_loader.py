"""Scenario files: the six shipped ones load and make physical sense; bad ones fail clearly."""
from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

from poke_interfaces_py import scenario_loader
from poke_interfaces_py.scenario import Divider, Scenario, Table
from poke_interfaces_py.scenario_loader import (ScenarioError, config_dir, load_scenario,
                                                scenario_names)

pytestmark = pytest.mark.unit

WORKSPACE_CONFIG = Path(__file__).resolve().parents[1] / 'config'
NAMES = [f's{i}' for i in range(1, 7)]
GRIPPER_OPENING = 0.10


@pytest.fixture(autouse=True)
def _workspace_config(monkeypatch: pytest.MonkeyPatch) -> None:
    """Test the files in this checkout, not a possibly stale installed copy."""
    monkeypatch.setenv('POKE_CONFIG_DIR', str(WORKSPACE_CONFIG))


def raw(name: str) -> dict[str, Any]:
    with (WORKSPACE_CONFIG / f'{name}.yaml').open() as f:
        return yaml.safe_load(f)


def distance(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


# --- the shipped scenarios ---------------------------------------------------------------

def test_all_six_scenarios_are_listed_and_load() -> None:
    assert scenario_names() == NAMES
    for name in NAMES:
        scenario = load_scenario(name)
        assert isinstance(scenario, Scenario)
        assert scenario.name == name
        assert scenario.source == str(WORKSPACE_CONFIG / f'{name}.yaml')


def test_load_by_path_equals_load_by_name() -> None:
    assert load_scenario(str(WORKSPACE_CONFIG / 's3.yaml')) == load_scenario('s3')


def test_obstacle_counts_and_divider() -> None:
    counts = {name: len(load_scenario(name).obstacles) for name in NAMES}
    assert counts == {'s1': 0, 's2': 2, 's3': 4, 's4': 0, 's5': 0, 's6': 0}
    assert [name for name in NAMES if load_scenario(name).divider is not None] == ['s5']


def test_s4_object_cannot_be_grasped() -> None:
    size = load_scenario('s4').object.size
    assert min(size[0], size[1]) > GRIPPER_OPENING


def test_s5_object_fits_through_the_tunnel() -> None:
    s5 = load_scenario('s5')
    wall = s5.divider
    assert wall is not None
    along = 0 if wall.along == 'x' else 1    # index of the wall's own axis
    start = (s5.object.start.x, s5.object.start.y)
    goal = s5.goal.position
    # Start and goal lie on opposite sides of the wall, the whole goal disc beyond it.
    assert (start[1 - along] - wall.at) * (goal[1 - along] - wall.at) < 0
    assert abs(goal[1 - along] - wall.at) - s5.goal.tolerance > wall.thickness / 2
    # The box (at yaw 0, as it starts) fits under the lintel and between the wall pieces.
    assert s5.object.start.yaw == 0.0
    assert wall.tunnel_height > s5.object.size[2]
    assert wall.tunnel_width > s5.object.size[along]


def test_s6_goal_is_out_of_robot_1_reach_and_in_robot_2_reach() -> None:
    s6 = load_scenario('s6')
    assert distance(s6.goal.position, s6.robots[0].base) > 0.85
    assert distance(s6.goal.position, s6.robots[1].base) < 0.80


@pytest.mark.parametrize('name', NAMES)
def test_goal_is_within_robot_2_radius(name: str) -> None:
    scenario = load_scenario(name)
    assert distance(scenario.goal.position, scenario.robots[1].base) < 0.80


@pytest.mark.parametrize('name', ['s2', 's3'])
def test_obstacles_leave_corridors_wider_than_the_object(name: str) -> None:
    """Along the obstacle row at the smallest x, some gap is wider than the box diagonal."""
    scenario = load_scenario(name)
    row_x = min(box.center[0] for box in scenario.obstacles)
    row = sorted(box.center[1] for box in scenario.obstacles if box.center[0] == row_x)
    half = scenario.obstacles[0].size[1] / 2
    gaps = [(b - half) - (a + half) for a, b in zip(row, row[1:])]
    gaps.append(scenario.table.y_max - (row[-1] + half))
    diagonal = math.hypot(*scenario.object.size[:2])
    assert max(gaps) > diagonal
    assert all(box.size == (0.08, 0.08, 0.10) for box in scenario.obstacles)


# --- config directory resolution ---------------------------------------------------------

def test_config_dir_from_environment() -> None:
    assert config_dir() == WORKSPACE_CONFIG


def test_names_resolve_in_env_dir_and_only_sN_files_are_listed(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for stem in ('s10', 's2', 'sim_bridge', 'planner'):
        (tmp_path / f'{stem}.yaml').write_text((WORKSPACE_CONFIG / 's1.yaml').read_text())
    monkeypatch.setenv('POKE_CONFIG_DIR', str(tmp_path))
    assert scenario_names() == ['s2', 's10']
    assert load_scenario('s10').source == str(tmp_path / 's10.yaml')


def test_installed_share_config_is_found_with_ament_index(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An install prefix on AMENT_PREFIX_PATH wins over a source checkout."""
    (tmp_path / 'share/ament_index/resource_index/packages').mkdir(parents=True)
    (tmp_path / 'share/ament_index/resource_index/packages/poke_interfaces_py').touch()
    (tmp_path / 'share/poke_interfaces_py/config').mkdir(parents=True)
    monkeypatch.delenv('POKE_CONFIG_DIR')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    assert config_dir() == tmp_path / 'share/poke_interfaces_py/config'


def without_env_or_ament(monkeypatch: pytest.MonkeyPatch, module_file: Path) -> None:
    """No override, no install prefix, and the loader module imported from `module_file`."""
    monkeypatch.delenv('POKE_CONFIG_DIR')
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    monkeypatch.setattr(scenario_loader, '__file__', str(module_file))


def test_source_checkout_falls_back_to_the_package_config(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    workspace = tmp_path.resolve() / 'ws'
    without_env_or_ament(
        monkeypatch, workspace / 'src/poke_interfaces_py/poke_interfaces_py/scenario_loader.py')
    assert config_dir() == workspace / 'src/poke_interfaces_py/config'


def test_installed_copy_without_ament_has_no_fallback(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    installed = (tmp_path / 'install/poke_interfaces_py/lib/python3.11/site-packages'
                 '/poke_interfaces_py/scenario_loader.py')
    without_env_or_ament(monkeypatch, installed)
    with pytest.raises(ScenarioError, match=r'no scenario config directory: set \$POKE_'):
        config_dir()
    with pytest.raises(ScenarioError, match='nowhere/s1.yaml: no such scenario file$'):
        load_scenario('nowhere/s1.yaml')   # a path needs no config directory


def test_unknown_name_lists_the_available_scenarios() -> None:
    with pytest.raises(ScenarioError, match=r's9\.yaml: no such scenario file \(available: s1, '):
        load_scenario('s9')


def test_missing_path() -> None:
    with pytest.raises(ScenarioError, match='nowhere/s1.yaml: no such scenario file'):
        load_scenario('nowhere/s1.yaml')


# --- invalid files -----------------------------------------------------------------------

Mutation = Callable[[dict[str, Any]], None]


def setitem(path: str, value: Any) -> Mutation:
    """A mutation that sets the dotted `path` (list indices as numbers) to `value`."""
    *parents, last = [int(k) if k.isdigit() else k for k in path.split('.')]

    def mutate(data: dict[str, Any]) -> None:
        for key in parents:
            data = data[key]
        data[last] = value
    return mutate


def delitem(path: str) -> Mutation:
    *parents, last = path.split('.')

    def mutate(data: dict[str, Any]) -> None:
        for key in parents:
            data = data[key]
        del data[last]
    return mutate


def write(tmp_path: Path, data: Any, name: str = 'bad.yaml') -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def load_mutated(tmp_path: Path, base: str, mutation: Mutation) -> Scenario:
    data = copy.deepcopy(raw(base))
    mutation(data)
    return load_scenario(str(write(tmp_path, data)))


WALL = [0.8, 0.0]             # a point inside s5's divider wall, beside the tunnel
UNDER_LINTEL = [0.50, 0.0]    # the tunnel's centre: under the lintel

BAD = [
    # (base scenario, mutation, dotted field, fragment of the problem)
    ('s1', setitem('colour', 'red'), 'colour', 'unknown key'),
    ('s1', setitem('table.frcition', 1.0), 'table.frcition', 'unknown key'),
    ('s1', setitem('robots.1.yaw', 0.0), 'robots[1].yaw', 'unknown key'),
    ('s1', setitem('object.start_pose', [0.4, 0.0, 0.0]), 'object.start_pose', 'unknown key'),
    ('s1', setitem('goal.yaw', 0.0), 'goal.yaw', 'unknown key'),
    ('s2', setitem('obstacles.0.height', 0.1), 'obstacles[0].height', 'unknown key'),
    ('s5', setitem('divider.tunnel.depth', 0.04), 'divider.tunnel.depth', 'unknown key'),
    ('s1', delitem('name'), 'name', 'missing required field'),
    ('s1', delitem('object.mass'), 'object.mass', 'missing required field'),
    ('s1', delitem('goal.tolerance'), 'goal.tolerance', 'missing required field'),
    ('s5', delitem('divider.tunnel.width'), 'divider.tunnel.width', 'missing required field'),
    ('s1', setitem('name', 7), 'name', 'expected a non-empty string'),
    ('s1', setitem('table', [0.15, 1.35]), 'table', 'expected a mapping'),
    ('s1', setitem('table.x', '0.15, 1.35'), 'table.x', 'expected 2 finite numbers'),
    ('s1', setitem('robots.0.base', [0.0, 0.0]), 'robots[0].base', 'expected 3 finite numbers'),
    ('s1', setitem('object.size', [0.09, 0.14]), 'object.size', 'expected 3 positive numbers'),
    ('s1', setitem('object.mass', '0.087'), 'object.mass', 'expected a positive number'),
    ('s1', setitem('goal.tolerance', True), 'goal.tolerance', 'expected a positive number'),
    ('s1', setitem('obstacles', {'center': [0.6, 0.0]}), 'obstacles', 'expected a list'),
    ('s1', setitem('object.start', [float('nan'), 0.0, 0.0]), 'object.start',
     'expected 3 finite numbers'),
    ('s1', setitem('table.friction', float('inf')), 'table.friction',
     'expected a positive number'),
    ('s2', setitem('obstacles.1.yaw', float('-inf')), 'obstacles[1].yaw',
     'expected a finite number'),
    ('s1', setitem('object.size', [0.09, 0.0, 0.05]), 'object.size',
     'expected 3 positive numbers'),
    ('s1', setitem('object.mass', 0.0), 'object.mass', 'expected a positive number'),
    ('s1', setitem('object.friction', -0.3), 'object.friction', 'expected a positive number'),
    ('s1', setitem('table.friction', 0), 'table.friction', 'expected a positive number'),
    ('s1', setitem('goal.tolerance', -0.01), 'goal.tolerance', 'expected a positive number'),
    ('s5', setitem('divider.thickness', 0.0), 'divider.thickness', 'expected a positive number'),
    ('s1', setitem('table.x', [1.35, 0.15]), 'table.x', 'min < max'),
    ('s1', setitem('table.y', [0.5, 0.5]), 'table.y', 'min < max'),
    ('s1', setitem('robots', [{'name': 'robot1', 'base': [0.0, 0.0, 0.0]}]), 'robots',
     'expected at least 2 robots'),
    ('s1', setitem('robots.1.name', 'robot1'), 'robots[1].name', 'duplicate robot name'),
    ('s1', setitem('object.start', [0.19, 0.0, 0.0]), 'object.start', 'off the table'),
    ('s1', setitem('object.start', [0.40, 0.45, 0.0]), 'object.start', 'off the table'),
    ('s1', setitem('goal.position', [1.40, 0.0]), 'goal.position', 'off the table'),
    ('s2', setitem('object.start', [0.60, 0.10, 0.0]), 'object.start', 'overlaps obstacles[0]'),
    ('s5', setitem('object.start', WALL + [0.0]), 'object.start', 'overlaps divider'),
    ('s2', setitem('goal.position', [0.61, -0.28]), 'goal.position', 'inside obstacles[1]'),
    ('s5', setitem('goal.position', WALL), 'goal.position', 'inside divider'),
    ('s2', setitem('obstacles.1.center', [0.60, -0.60]), 'obstacles[1].center', 'off the table'),
    ('s5', setitem('divider.tunnel.width', 1.2), 'divider.tunnel.width', 'does not fit'),
    ('s5', setitem('divider.tunnel.center', 1.30), 'divider.tunnel.width', 'does not fit'),
    ('s5', setitem('divider.tunnel.height', 0.25), 'divider.tunnel.height',
     'must be lower than divider.height'),
    ('s5', setitem('divider.at', 0.49), 'divider.at', 'not inside the table'),
    ('s5', setitem('divider.along', 'z'), 'divider.along', "expected 'x' or 'y', got 'z'"),
    ('s5', delitem('divider.tunnel.center'), 'divider.tunnel.center', 'missing required field'),
    ('s5', setitem('divider.tunnel.center', 'middle'), 'divider.tunnel.center',
     'expected a finite number'),
]


@pytest.mark.parametrize('base, mutation, field, problem', BAD,
                         ids=[f'{field}:{problem}' for _, _, field, problem in BAD])
def test_invalid_file_names_file_and_field(tmp_path: Path, base: str, mutation: Mutation,
                                           field: str, problem: str) -> None:
    with pytest.raises(ScenarioError) as info:
        load_mutated(tmp_path, base, mutation)
    message = str(info.value)
    assert message.startswith(f'{tmp_path / "bad.yaml"}: {field}: '), message
    assert problem in message, message


def test_message_shows_the_offending_value(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_mutated(tmp_path, 's2', setitem('obstacles.1.size', [0.1, -0.2, 0.1]))
    assert str(info.value) == (f'{tmp_path / "bad.yaml"}: obstacles[1].size: '
                               'expected 3 positive numbers, got [0.1, -0.2, 0.1]')


def test_overlap_uses_the_oriented_footprint(tmp_path: Path) -> None:
    """Beside obstacle B the box fits lengthwise along y (yaw 0) but not turned by 90 deg."""
    assert load_mutated(tmp_path, 's2', setitem('object.start', [0.70, -0.27, 0.0]))
    with pytest.raises(ScenarioError, match=r'object\.start: .* overlaps obstacles\[1\]'):
        load_mutated(tmp_path, 's2', setitem('object.start', [0.70, -0.27, math.pi / 2]))


def test_object_under_the_lintel_is_allowed_only_if_lower_than_the_tunnel(
        tmp_path: Path) -> None:
    in_tunnel = load_mutated(tmp_path, 's5', setitem('object.start', UNDER_LINTEL + [0.0]))
    assert in_tunnel.object.start.x == UNDER_LINTEL[0]
    in_tunnel_goal = load_mutated(tmp_path, 's5', setitem('goal.position', UNDER_LINTEL))
    assert in_tunnel_goal.goal.position == tuple(UNDER_LINTEL)

    def tall_object_in_tunnel(data: dict[str, Any]) -> None:
        data['object']['size'] = [0.09, 0.14, 0.10]
        data['object']['start'] = UNDER_LINTEL + [0.0]
    with pytest.raises(ScenarioError, match='object.start: .* overlaps divider'):
        load_mutated(tmp_path, 's5', tall_object_in_tunnel)


def along_y(data: dict[str, Any]) -> None:
    """s5 turned into a wall along y at x = 0.62 (tunnel at y in [-0.1, 0.1])."""
    data['divider'].update(along='y', at=0.62)
    data['divider']['tunnel']['center'] = 0.0
    data['object']['start'] = [0.42, 0.0, 0.0]
    data['goal']['position'] = [0.80, 0.0]


def test_divider_along_y_is_checked_across_x(tmp_path: Path) -> None:
    scenario = load_mutated(tmp_path, 's5', along_y)
    assert scenario.divider is not None and scenario.divider.along == 'y'

    def start_in_wall(data: dict[str, Any]) -> None:
        along_y(data)
        data['object']['start'] = [0.62, -0.3, 0.0]
    with pytest.raises(ScenarioError, match='object.start: .* overlaps divider'):
        load_mutated(tmp_path, 's5', start_in_wall)

    def wall_off_the_table(data: dict[str, Any]) -> None:
        along_y(data)
        data['divider']['at'] = 1.34
    with pytest.raises(ScenarioError, match=r'divider\.at: the wall spans x \(1\.32, 1\.36\)'):
        load_mutated(tmp_path, 's5', wall_off_the_table)


TABLE = Table(0.15, 1.35, -0.5, 0.5)


@pytest.mark.parametrize('along, at, center, piece_count', [
    ('x', 0.0, 0.50, 2),     # s5: along x, tunnel inside the span
    ('y', 0.62, 0.0, 2),     # along y, tunnel in the middle
    ('y', 0.62, -0.40, 1),   # tunnel at the table edge: only one piece on the table
])
def test_divider_boxes_are_wall_pieces_then_the_lintel(along: str, at: float, center: float,
                                                       piece_count: int) -> None:
    divider = Divider(along=along, at=at, thickness=0.04, height=0.25, tunnel_center=center,
                      tunnel_width=0.20, tunnel_height=0.08)
    i = 0 if along == 'x' else 1           # the wall's own axis; 1 - i is across it
    span = (TABLE.x_min, TABLE.x_max) if along == 'x' else (TABLE.y_min, TABLE.y_max)
    assert divider.span(TABLE) == span
    *pieces, lintel = divider.boxes(TABLE)
    for box in pieces + [lintel]:
        assert box.yaw == 0.0
        assert box.center[1 - i] == at and box.size[1 - i] == 0.04
    # The lintel spans the tunnel, from the tunnel height to the wall height.
    assert lintel.base_z == 0.08
    assert lintel.center[i] == center
    assert lintel.size[i] == pytest.approx(0.20)
    assert lintel.size[2] == pytest.approx(0.25 - 0.08)
    # The pieces stand on the table, full height, and with the tunnel cover the span.
    assert all(box.base_z == 0.0 and box.size[2] == 0.25 for box in pieces)
    intervals = sorted((box.center[i] - box.size[i] / 2, box.center[i] + box.size[i] / 2)
                       for box in pieces + [lintel])
    assert intervals[0][0] == pytest.approx(span[0])
    assert intervals[-1][1] == pytest.approx(span[1])
    assert all(a[1] == pytest.approx(b[0]) for a, b in zip(intervals, intervals[1:]))
    assert len(pieces) == piece_count


def test_object_taller_than_the_tunnel_is_not_an_error(tmp_path: Path) -> None:
    scenario = load_mutated(tmp_path, 's5', setitem('object.size', [0.09, 0.14, 0.10]))
    assert scenario.divider is not None
    assert scenario.object.size[2] > scenario.divider.tunnel_height


def test_optional_fields_take_their_defaults(tmp_path: Path) -> None:
    data = raw('s2')
    del data['table']['friction']
    data['obstacles'][0].pop('yaw', None)
    scenario = load_scenario(str(write(tmp_path, data)))
    assert scenario.table.friction == 1.0
    assert scenario.obstacles[0].yaw == 0.0


@pytest.mark.parametrize('text, problem', [
    ('name: s1\nname: s2\n', "line 2, column 1: duplicate key 'name'"),
    ('table: {x: [0.1, 1.0]\n', 'invalid YAML: line 2'),
    ('- just\n- a list\n', 'expected a mapping'),
    ('', 'expected a mapping'),
])
def test_unparsable_or_non_mapping_file(tmp_path: Path, text: str, problem: str) -> None:
    path = tmp_path / 'broken.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    assert str(info.value).startswith(f'{path}: ')
    assert problem in str(info.value)
