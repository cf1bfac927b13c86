"""The tree is the architecture: what the modules of each folder may import (README, Layout).

- `poke_planner/planning/` and `poke_planner/execution/` are ROS-free and reach the simulator
  only through the Propagator protocol: none of their modules imports rclpy or pybullet,
  directly or through what it imports.
- `poke_interfaces_py` is ROS-free outside the modules that convert to and from ROS or wrap
  rclpy (ROS_SIDE).

Each group is imported in a fresh interpreter, module by module, so the first module that
pulls a forbidden package in is the one named.
"""
from __future__ import annotations

import json
import pkgutil
import subprocess
import sys

import pytest

import poke_interfaces_py
import poke_planner.execution
import poke_planner.planning

pytestmark = pytest.mark.unit

ROS_SIDE = {'conversions', 'health', 'markers', 'parameters', 'qos', 'spinning',
            'strike_interface', 'validation'}
"""poke_interfaces_py's modules that speak ROS: message conversions (RViz markers too) and
rclpy helpers."""

_PROBE = '''
import importlib, json, sys
found = {}
for name in sys.argv[2:]:
    importlib.import_module(name)
    for forbidden in json.loads(sys.argv[1]):
        if forbidden in sys.modules and forbidden not in found:
            found[forbidden] = name
print(json.dumps(found))
'''


def modules_of(package: object, skip: set[str] = frozenset()) -> list[str]:
    """Every module below `package`, by dotted name, except the direct children in `skip`."""
    prefix = package.__name__ + '.'
    return [package.__name__] + sorted(
        info.name for info in pkgutil.walk_packages(package.__path__, prefix)
        if info.name[len(prefix):].split('.')[0] not in skip)


def first_importers(modules: list[str], forbidden: list[str]) -> dict[str, str]:
    """forbidden package -> the first of `modules` whose import loaded it."""
    done = subprocess.run([sys.executable, '-c', _PROBE, json.dumps(forbidden), *modules],
                          capture_output=True, text=True, timeout=120, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize('package', [poke_planner.planning, poke_planner.execution],
                         ids=['planning', 'execution'])
def test_the_planning_and_execution_libraries_import_neither_rclpy_nor_pybullet(package):
    modules = modules_of(package)
    assert len(modules) > 1
    assert first_importers(modules, ['rclpy', 'pybullet', 'poke_sim_bridge']) == {}


def test_the_contract_package_is_ros_free_outside_its_ros_side_modules():
    modules = modules_of(poke_interfaces_py, skip=ROS_SIDE)
    assert 'poke_interfaces_py.geometry' in modules
    assert first_importers(modules, ['rclpy', 'pybullet']) == {}


def test_the_probe_finds_a_module_that_imports_rclpy():
    """The check above can fail: a ROS-side module is caught."""
    assert first_importers(['poke_interfaces_py.names', 'poke_interfaces_py.qos'],
                           ['rclpy']) == {'rclpy': 'poke_interfaces_py.qos'}
