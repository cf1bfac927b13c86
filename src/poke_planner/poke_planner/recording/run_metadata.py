"""What a bag stores beside its messages, so that it explains itself without anything else.

The recorder puts it into the bag's rosbag2 `custom_data` (string to string; `bag_writer`
says where rosbag2 tools and MCAP readers find it), under these keys:

    pokerrt.version              poke_planner's version (its package.xml)
    pokerrt.git                  `git describe --always --dirty` of the git checkout the
                                 running code lies in (absent for an installed release)
    pokerrt.recording_started    when the recorder started, ISO 8601 in UTC
    pokerrt.scenario             the text of the scenario file the sim bridge runs
    pokerrt.scenario_file        where that file was read
    pokerrt.parameters/<node>    a node's parameters as `ros2 param dump` writes them (YAML),
                                 usable again with `--ros-args --params-file`

ROS-free: the recorder turns parameter messages into Python values, this module turns them
into text and, for the report, the text back into values.
"""
from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import yaml

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.scenario_loader import ScenarioError, parse_scenario, resolve_scenario_path

PACKAGE = 'poke_planner'
VERSION_KEY = 'pokerrt.version'
GIT_KEY = 'pokerrt.git'
STARTED_KEY = 'pokerrt.recording_started'
SCENARIO_KEY = 'pokerrt.scenario'
SCENARIO_FILE_KEY = 'pokerrt.scenario_file'
PARAMETERS_KEY = 'pokerrt.parameters'
"""Followed by the node's fully qualified name: 'pokerrt.parameters/planner_node'."""
ROS_PARAMETERS = 'ros__parameters'
GIT_TIMEOUT_S = 10.0


class MetadataError(ValueError):
    """A bag's stored metadata cannot be read back; the text says which entry and why."""


def package_version(package: str = PACKAGE) -> str:
    """The <version> of `package`'s installed package.xml ('unknown' if ament_index does not
    find the package: the install's setup.bash was not sourced)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        manifest = Path(get_package_share_directory(package)) / 'package.xml'
        return ElementTree.parse(manifest).getroot().findtext('version', 'unknown').strip()
    except (ImportError, LookupError, ValueError, OSError, ElementTree.ParseError):
        return 'unknown'


def git_describe(directory: Path) -> str:
    """`git describe --always --dirty` in `directory`; '' outside a git checkout or without
    git."""
    try:
        done = subprocess.run(['git', 'describe', '--always', '--dirty'], cwd=directory,
                              capture_output=True, text=True, timeout=GIT_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired):
        return ''
    return done.stdout.strip() if done.returncode == 0 else ''


def recording_metadata(started: datetime) -> dict[str, str]:
    """The entries known when a recording starts: the project's version and the start time."""
    entries = {VERSION_KEY: package_version(), STARTED_KEY: started.astimezone(timezone.utc)
               .isoformat(timespec='milliseconds')}
    git = git_describe(Path(__file__).resolve().parent)
    if git:
        entries[GIT_KEY] = git
    return entries


def scenario_metadata(name_or_path: str) -> dict[str, str]:
    """The entries of the scenario a node's `scenario` parameter names (a name such as 's3' or
    a path, resolved as `scenario_loader` does); ScenarioError if the file cannot be read."""
    path = resolve_scenario_path(name_or_path)
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f'{path}: cannot read: {exc}') from None
    return {SCENARIO_KEY: text, SCENARIO_FILE_KEY: str(path.resolve())}


def parameters_key(node: str) -> str:
    """The custom_data key of a node's parameters; `node` is fully qualified ('/planner_node')."""
    return PARAMETERS_KEY + node


def parameters_metadata(node: str, values: Mapping[str, object]) -> dict[str, str]:
    """The entry of a node's parameters (name -> Python value, names dotted as ROS 2 has them),
    in `ros2 param dump` form: `{node: {ros__parameters: {...}}}` with dotted names nested."""
    text = yaml.safe_dump({node: {ROS_PARAMETERS: _nested(values)}}, sort_keys=True,
                          default_flow_style=False)
    return {parameters_key(node): text}


def _nested(values: Mapping[str, object]) -> dict[str, object]:
    """'a.b' -> {'a': {'b': ...}}; a name below another parameter's name ('a' and 'a.b' both
    set) stays whole, as it would in a hand-written parameter file."""
    tree: dict[str, object] = {}
    for name, value in sorted(values.items()):
        *path, leaf = name.split('.')
        branch = tree
        for part in path:
            branch = branch.setdefault(part, {})
            if not isinstance(branch, dict):
                tree[name] = value
                break
        else:
            branch[leaf] = value
    return tree


def _flat(tree: Mapping[str, object], prefix: str = '') -> dict[str, object]:
    """The inverse of `_nested`: dotted names to values."""
    values: dict[str, object] = {}
    for key, value in tree.items():
        if isinstance(value, Mapping):
            values.update(_flat(value, f'{prefix}{key}.'))
        else:
            values[f'{prefix}{key}'] = value
    return values


def read_custom_data(bag_dir: Path) -> dict[str, str]:
    """The custom_data of the rosbag2 bag in `bag_dir`, from its metadata.yaml (rosbags'
    readers do not expose it); MetadataError if that file cannot be read as a bag's."""
    path = bag_dir / 'metadata.yaml'
    try:
        document = yaml.safe_load(path.read_text(encoding='utf-8'))
        data = document['rosbag2_bagfile_information'].get('custom_data') or {}
    except (OSError, UnicodeDecodeError, yaml.YAMLError, TypeError, KeyError,
            AttributeError) as exc:
        raise MetadataError(f'{path} is not the metadata of a rosbag2 bag: {exc!r}') from None
    if not all(isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
        raise MetadataError(f'{path}: custom_data is not a mapping of strings to strings')
    return data


@dataclass(frozen=True)
class RunMetadata:
    """A bag's stored metadata, read back ('' and {} for what a bag does not hold: bags of
    recorders before this one hold none of it)."""

    version: str = ''
    git: str = ''
    recording_started: str = ''
    scenario_text: str = ''
    scenario_file: str = ''
    parameters: Mapping[str, Mapping[str, object]] = field(default_factory=dict)
    """Fully qualified node name -> parameter name (dotted) -> value."""

    @classmethod
    def from_custom_data(cls, data: Mapping[str, str]) -> RunMetadata:
        """The metadata in a bag's custom_data; MetadataError if a parameter entry is not the
        YAML this module writes."""
        parameters = {}
        for key, text in data.items():
            if key.startswith(PARAMETERS_KEY + '/'):
                node = key[len(PARAMETERS_KEY):]
                parameters[node] = _parameters_of(node, key, text)
        return cls(version=data.get(VERSION_KEY, ''), git=data.get(GIT_KEY, ''),
                   recording_started=data.get(STARTED_KEY, ''),
                   scenario_text=data.get(SCENARIO_KEY, ''),
                   scenario_file=data.get(SCENARIO_FILE_KEY, ''), parameters=parameters)

    def scenario(self, source: str) -> Scenario | None:
        """The stored scenario (None if the bag holds none); ScenarioError if it is invalid.
        `source` names it in errors."""
        return parse_scenario(self.scenario_text, source) if self.scenario_text else None

    def parameter(self, name: str) -> object | None:
        """The value of parameter `name` of the first node (by name) that has it, or None."""
        return next((self.parameters[node][name] for node in sorted(self.parameters)
                     if name in self.parameters[node]), None)

    def version_text(self) -> str:
        """'0.1.0 (git c87e793-dirty)', '0.1.0', or '' if the bag does not say."""
        return f'{self.version} (git {self.git})' if self.git else self.version


def _parameters_of(node: str, key: str, text: str) -> dict[str, object]:
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MetadataError(f'custom_data {key!r} is not YAML: {exc}') from None
    entry = document.get(node) if isinstance(document, dict) else None
    tree = entry.get(ROS_PARAMETERS) if isinstance(entry, dict) else None
    if not isinstance(tree, dict):
        raise MetadataError(f"custom_data {key!r} is not a parameter file of {node} "
                            f"({{{node}: {{{ROS_PARAMETERS}: ...}}}})")
    return _flat(tree)
