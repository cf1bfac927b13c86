"""poke_stack.launch.py: installed to share, valid Python, and it starts the same nodes with
the same executables, parameter files and parameters as the project's own launcher.

`launch` and `launch_ros` are not on PyPI, so the test gives the launch file stand-ins that
record what it builds (the few classes it uses, with their real signatures' keywords) and
runs its OpaqueFunction as `ros2 launch` would, with resolved arguments.
"""
from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory

from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.tools.launcher import EXECUTOR, PLANNER, RECORDER, SIM_BRIDGE
from poke_planner.tools.stack_session import stack_nodes

pytestmark = pytest.mark.unit

LAUNCH_FILE = Path(get_package_share_directory('poke_planner')) / 'launch' / \
    'poke_stack.launch.py'


class Recorded:
    """A stand-in for a launch class: keeps its arguments."""

    def __init__(self, *args, **kwargs) -> None:
        self.args, self.kwargs = args, kwargs


class LaunchContext:
    def __init__(self, configurations: dict[str, str]) -> None:
        self.launch_configurations = configurations


@pytest.fixture
def launch_module(monkeypatch: pytest.MonkeyPatch) -> types.ModuleType:
    """The installed launch file, imported against recording stand-ins of launch/launch_ros."""
    stand_ins = {
        'launch': {'LaunchDescription': type('LaunchDescription', (Recorded,), {})},
        'launch.actions': {'DeclareLaunchArgument': type('DeclareLaunchArgument', (Recorded,), {}),
                           'OpaqueFunction': type('OpaqueFunction', (Recorded,), {})},
        'launch_ros': {},
        'launch_ros.actions': {'Node': type('Node', (Recorded,), {})},
    }
    for name, attributes in stand_ins.items():
        module = types.ModuleType(name)
        module.__dict__.update(attributes)
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location('poke_stack_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def launched(module: types.ModuleType, **given: str) -> tuple[dict[str, str], list[Recorded]]:
    """The declared arguments (name -> default) and the Node actions for `given` arguments
    on top of the defaults, as `ros2 launch` resolves them."""
    entities = module.generate_launch_description().args[0]
    declared = {e.args[0]: e.kwargs['default_value'] for e in entities
                if type(e).__name__ == 'DeclareLaunchArgument'}
    (opaque,) = [e for e in entities if type(e).__name__ == 'OpaqueFunction']
    return declared, opaque.kwargs['function'](LaunchContext({**declared, **given}))


def test_the_launch_file_is_installed_and_compiles():
    assert LAUNCH_FILE.is_file()
    compile(LAUNCH_FILE.read_text(), str(LAUNCH_FILE), 'exec')


def test_it_declares_the_arguments_a_user_passes(launch_module):
    declared, _ = launched(launch_module)
    assert {'scenario', 'planner', 'record', 'use_sim_time'} <= set(declared)


@pytest.mark.parametrize('record', ['false', 'true'])
def test_it_starts_what_the_projects_launcher_starts(launch_module, tmp_path, record):
    bag = str(tmp_path / 'bag')
    _, nodes = launched(launch_module, scenario='s5', planner='pokerrt', record=record, bag=bag,
                        real_time_factor='1.0')
    expected = stack_nodes(load_scenario('s5'), 1.0, None, bag if record == 'true' else None,
                           {PLANNER: {'planner': 'pokerrt'}}, use_sim_time=True)
    assert [n.kwargs['executable'] for n in nodes] == [s.executable for s in expected]
    assert {n.kwargs['executable'] for n in nodes} == (
        {SIM_BRIDGE, PLANNER, EXECUTOR} | ({RECORDER} if record == 'true' else set()))
    for node, spec in zip(nodes, expected):
        assert node.kwargs['package'] == spec.package
        *params_files, parameters = node.kwargs['parameters']
        assert params_files == spec.params_files and parameters == spec.parameters
        assert all(Path(path).is_file() for path in params_files)
    planner = next(n for n in nodes if n.kwargs['executable'] == PLANNER)
    assert planner.kwargs['parameters'][-1]['planner'] == 'pokerrt'
