"""Load and validate scenario files (`config/s1.yaml` ... `s6.yaml`) into `Scenario` objects.

Validation is strict so that a typo in a scenario file fails loudly at start-up instead of
producing a silently different world: every problem raises `ScenarioError`, whose message
names the file and the dotted field, e.g.
``config/s2.yaml: obstacles[1].size: expected 3 positive numbers, got [0.1, -0.2, 0.1]``.
The schema and the reasoning behind the six scenarios are in `docs/scenario_schema.md`.
"""
from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any, NoReturn

import yaml

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import (Box, Divider, GoalRegion, ObjectSpec, Robot, Scenario,
                                         Table)

CONFIG_DIR_ENV = 'POKE_CONFIG_DIR'
_SCENARIO_FILE = re.compile(r's(\d+)\.yaml')


class ScenarioError(ValueError):
    """A scenario file is missing, unreadable or invalid; the message names file and field."""


def config_dir() -> Path:
    """The directory bare scenario names resolve in; first match wins.

    1. `$POKE_CONFIG_DIR`, if set;
    2. the installed share directory `<prefix>/share/poke_interfaces_py/config`, if
       ament_index finds the package (after sourcing the install's `setup.bash`);
    3. only if this module is imported from a source checkout, i.e. it lies at
       `<package>/poke_interfaces_py/` of a source tree: the package's own `config/`.

    Raises `ScenarioError` if none applies (an installed copy imported without its prefix on
    `AMENT_PREFIX_PATH`): a path relative to an installed file would point nowhere useful.
    """
    env = os.environ.get(CONFIG_DIR_ENV)
    if env:
        return Path(env)
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory('poke_interfaces_py', print_warning=False))
    except (ImportError, LookupError, OSError, ValueError):
        share = None
    if share is not None and (share / 'config').is_dir():
        return share / 'config'
    here = Path(__file__).resolve()
    if here.parents[2].name == 'src':
        return here.parents[1] / 'config'
    raise ScenarioError(f'no scenario config directory: set ${CONFIG_DIR_ENV} or source the '
                        "install's setup.bash so that ament_index finds poke_interfaces_py")


def scenario_names() -> list[str]:
    """Names of the scenario files `s<N>.yaml` in `config_dir()`, in numeric order."""
    found = [(int(m.group(1)), m.group(0)[:-5]) for p in config_dir().glob('s*.yaml')
             if (m := _SCENARIO_FILE.fullmatch(p.name))]
    return [name for _, name in sorted(found)]


def _is_bare_name(text: str) -> bool:
    """True for a scenario name ('s3'); a path contains a separator or ends in '.yaml'."""
    return not ('/' in text or os.sep in text or text.endswith('.yaml'))


def resolve_scenario_path(name_or_path: str | os.PathLike[str]) -> Path:
    """Path of a scenario: a bare name ('s3') is looked up in `config_dir()`.

    Anything containing a path separator or ending in '.yaml' is taken as a path.
    """
    text = os.fspath(name_or_path)
    return config_dir() / f'{text}.yaml' if _is_bare_name(text) else Path(text)


def load_scenario(name_or_path: str | os.PathLike[str]) -> Scenario:
    """Load and validate a scenario given by name ('s3') or path; raises `ScenarioError`."""
    path = resolve_scenario_path(name_or_path)
    if not path.is_file():
        if _is_bare_name(os.fspath(name_or_path)):
            available = ', '.join(scenario_names()) or 'none'
            raise ScenarioError(f'{path}: no such scenario file (available: {available})')
        raise ScenarioError(f'{path}: no such scenario file')
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f'{path}: cannot read: {exc}') from exc
    return parse_scenario(text, str(path))


def parse_scenario(text: str, source: str) -> Scenario:
    """Validate the text of a scenario file (as a bag stores it, say); `source` names it in
    errors and becomes `Scenario.source`. Raises `ScenarioError`."""
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f'line {mark.line + 1}, column {mark.column + 1}: ' if mark else ''
        raise ScenarioError(f'{source}: invalid YAML: {where}{exc.problem}') from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{source}: cannot read: {exc}') from exc
    return _Reader(source).scenario(data)


class _StrictLoader(yaml.SafeLoader):
    """A SafeLoader that refuses duplicate keys (plain PyYAML silently keeps the last one)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        self.flatten_mapping(node)
        seen: set[str] = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                if key_node.value in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f'duplicate key {key_node.value!r}', key_node.start_mark)
                seen.add(key_node.value)
        return super().construct_mapping(node, deep)


def _field(prefix: str, key: str | int) -> str:
    """Dotted field name: _field('obstacles', 1) == 'obstacles[1]', _field('a', 'b') == 'a.b'."""
    if isinstance(key, int):
        return f'{prefix}[{key}]'
    return f'{prefix}.{key}' if prefix else key


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _fmt(*values: float) -> str:
    return '(' + ', '.join(f'{v:g}' for v in values) + ')'


class _Reader:
    """Typed, checked access to the parsed YAML of one file; every failure names the field."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, field: str, problem: str) -> NoReturn:
        raise ScenarioError(f'{self.file}: {field}: {problem}' if field else
                            f'{self.file}: {problem}')

    def mapping(self, value: Any, field: str, required: tuple[str, ...],
                optional: tuple[str, ...] = ()) -> dict[str, Any]:
        """A mapping with exactly the `required` keys plus any of the `optional` ones."""
        if not isinstance(value, dict):
            self.fail(field, f'expected a mapping with keys {", ".join(required + optional)}, '
                             f'got {value!r}')
        allowed = required + optional
        for key in value:
            if key not in allowed:
                self.fail(_field(field, str(key)),
                          f'unknown key (allowed here: {", ".join(allowed)})')
        for key in required:
            if key not in value:
                self.fail(_field(field, key), 'missing required field')
        return value

    def sequence(self, value: Any, field: str, what: str) -> list[Any]:
        if not isinstance(value, list):
            self.fail(field, f'expected a list of {what}, got {value!r}')
        return value

    def text(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(field, f'expected a non-empty string, got {value!r}')
        return value

    def number(self, value: Any, field: str, positive: bool = False) -> float:
        """A finite int or float (YAML booleans and quoted numbers are refused)."""
        if not _is_number(value) or not math.isfinite(value) or (positive and value <= 0):
            self.fail(field, f'expected a {"positive" if positive else "finite"} number, '
                             f'got {value!r}')
        return float(value)

    def numbers(self, value: Any, field: str, count: int,
                positive: bool = False) -> tuple[float, ...]:
        """A list of exactly `count` finite (optionally positive) numbers."""
        if (not isinstance(value, list) or len(value) != count
                or not all(_is_number(v) and math.isfinite(v) and (not positive or v > 0)
                           for v in value)):
            self.fail(field, f'expected {count} {"positive" if positive else "finite"} numbers, '
                             f'got {value!r}')
        return tuple(float(v) for v in value)

    # --- sections -----------------------------------------------------------------------

    def scenario(self, data: Any) -> Scenario:
        top = self.mapping(data, '', ('name', 'description', 'table', 'robots', 'object', 'goal'),
                           ('obstacles', 'divider'))
        name = self.text(top['name'], 'name')
        description = self.text(top['description'], 'description')
        table = self.table(top['table'])
        robots = self.robots(top['robots'])
        obj = self.object(top['object'])
        goal = self.goal(top['goal'])
        obstacles = tuple(self.obstacle(o, _field('obstacles', i)) for i, o in
                          enumerate(self.sequence(top.get('obstacles', []), 'obstacles',
                                                  'obstacle mappings')))
        divider = self.divider(top['divider'], table) if 'divider' in top else None
        scenario = Scenario(name=name, description=description, table=table, robots=robots,
                            object=obj, goal=goal, obstacles=obstacles, divider=divider,
                            source=self.file)
        self.check_placement(scenario)
        return scenario

    def table(self, value: Any) -> Table:
        m = self.mapping(value, 'table', ('x', 'y'), ('friction',))
        bounds = []
        for axis in ('x', 'y'):
            lo, hi = self.numbers(m[axis], _field('table', axis), 2)
            if lo >= hi:
                self.fail(_field('table', axis), f'expected [min, max] with min < max, '
                                                 f'got {m[axis]!r}')
            bounds += [lo, hi]
        friction = self.number(m.get('friction', 1.0), 'table.friction', positive=True)
        return Table(*bounds, friction=friction)

    def robots(self, value: Any) -> tuple[Robot, ...]:
        items = self.sequence(value, 'robots', 'robot mappings')
        if len(items) < 2:
            self.fail('robots', f'expected at least 2 robots (robot 1 pokes, robot 2 reaches '
                                f'the goal region), got {len(items)}')
        robots: list[Robot] = []
        for i, item in enumerate(items):
            field = _field('robots', i)
            m = self.mapping(item, field, ('name', 'base'))
            name = self.text(m['name'], _field(field, 'name'))
            if any(r.name == name for r in robots):
                self.fail(_field(field, 'name'), f'duplicate robot name {name!r}')
            robots.append(Robot(name, self.numbers(m['base'], _field(field, 'base'), 3)))
        return tuple(robots)

    def object(self, value: Any) -> ObjectSpec:
        m = self.mapping(value, 'object', ('size', 'mass', 'friction', 'start'))
        return ObjectSpec(size=self.numbers(m['size'], 'object.size', 3, positive=True),
                          mass=self.number(m['mass'], 'object.mass', positive=True),
                          friction=self.number(m['friction'], 'object.friction', positive=True),
                          start=PlanarPose(*self.numbers(m['start'], 'object.start', 3)))

    def goal(self, value: Any) -> GoalRegion:
        m = self.mapping(value, 'goal', ('position', 'tolerance'))
        return GoalRegion(position=self.numbers(m['position'], 'goal.position', 2),
                          tolerance=self.number(m['tolerance'], 'goal.tolerance', positive=True))

    def obstacle(self, value: Any, field: str) -> Box:
        m = self.mapping(value, field, ('center', 'size'), ('yaw',))
        return Box(center=self.numbers(m['center'], _field(field, 'center'), 2),
                   size=self.numbers(m['size'], _field(field, 'size'), 3, positive=True),
                   yaw=self.number(m.get('yaw', 0.0), _field(field, 'yaw')))

    def divider(self, value: Any, table: Table) -> Divider:
        m = self.mapping(value, 'divider', ('along', 'at', 'thickness', 'height', 'tunnel'))
        t = self.mapping(m['tunnel'], 'divider.tunnel', ('center', 'width', 'height'))
        if m['along'] not in ('x', 'y'):
            self.fail('divider.along', f"expected 'x' or 'y', got {m['along']!r}")
        divider = Divider(
            along=m['along'],
            at=self.number(m['at'], 'divider.at'),
            thickness=self.number(m['thickness'], 'divider.thickness', positive=True),
            height=self.number(m['height'], 'divider.height', positive=True),
            tunnel_center=self.number(t['center'], 'divider.tunnel.center'),
            tunnel_width=self.number(t['width'], 'divider.tunnel.width', positive=True),
            tunnel_height=self.number(t['height'], 'divider.tunnel.height', positive=True))
        across = 'y' if divider.along == 'x' else 'x'
        across_range = ((table.y_min, table.y_max) if divider.along == 'x'
                        else (table.x_min, table.x_max))
        w0, w1 = divider.at - divider.thickness / 2, divider.at + divider.thickness / 2
        if w0 <= across_range[0] or w1 >= across_range[1]:
            self.fail('divider.at', f'the wall spans {across} {_fmt(w0, w1)}, which is not inside '
                                    f'the table {across} range {_fmt(*across_range)}')
        span = divider.span(table)
        t0 = divider.tunnel_center - divider.tunnel_width / 2
        t1 = divider.tunnel_center + divider.tunnel_width / 2
        if t0 < span[0] or t1 > span[1]:
            self.fail('divider.tunnel.width', f'the tunnel spans {divider.along} {_fmt(t0, t1)}, '
                      f'which does not fit in the table {divider.along} range {_fmt(*span)}')
        if divider.tunnel_height >= divider.height:
            self.fail('divider.tunnel.height', f'{divider.tunnel_height:g} must be lower than '
                                               f'divider.height {divider.height:g}')
        return divider

    def check_placement(self, s: Scenario) -> None:
        """Cross-field checks: start and goal on the table and clear of obstacles/divider."""
        t = s.table
        table_range = f'x {_fmt(t.x_min, t.x_max)}, y {_fmt(t.y_min, t.y_max)}'
        for i, box in enumerate(s.obstacles):
            if not t.contains(*box.center):
                self.fail(_field(_field('obstacles', i), 'center'),
                          f'{_fmt(*box.center)} is off the table ({table_range})')
        labelled = [(_field('obstacles', i), box) for i, box in enumerate(s.obstacles)]
        if s.divider is not None:
            labelled += [('divider', box) for box in s.divider.boxes(t)]

        start, height = s.object.start, s.object.size[2]
        footprint = s.object.footprint()
        at = _fmt(start.x, start.y, start.yaw)
        if not all(t.contains(x, y) for x, y in footprint):
            self.fail('object.start',
                      f'the object footprint at {at} reaches off the table ({table_range})')
        for label, box in labelled:
            if box.blocks(footprint, height):
                self.fail('object.start', f'the object footprint at {at} overlaps {label}')

        gx, gy = s.goal.position
        if not t.contains(gx, gy):
            self.fail('goal.position', f'{_fmt(gx, gy)} is off the table ({table_range})')
        for label, box in labelled:
            if box.base_z < height and box.contains(gx, gy):
                self.fail('goal.position', f'{_fmt(gx, gy)} is inside {label}')
