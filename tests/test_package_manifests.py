"""Every package's package.xml names what its code imports, so `rosdep install --from-paths
src` installs everything the nodes need, and its setup.py is what bloom and sdist builds
expect (no deprecated arguments, no data files outside the package)."""
from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

SRC = Path(__file__).resolve().parents[1] / 'src'
PACKAGES = sorted(path.parent.name for path in SRC.glob('*/package.xml'))

ROSDEP_KEYS = {
    'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
    'pybullet': 'python3-pybullet-pip', 'pybullet_data': 'python3-pybullet-pip',
    'rosbags': 'python3-rosbags-pip',
    'pytest': 'python3-pytest', 'hypothesis': 'python3-hypothesis',
    'tqdm': 'python3-tqdm',
}
"""rosdep keys of the Python modules that are not ROS packages (rosdep's python.yaml)."""

OPTIONAL_EXTRAS = {'ompl', 'distributed'}
"""Modules only benchmark tools import, from the workspace's pinned requirements: OMPL's
planners (ompl_*, requirements-ompl.txt) and Dask distributed (make bench-table). No node
needs them, and no rosdep key is known to install them: a key that does not exist would make
`rosdep install` fail for everyone, so none is declared."""


def imported_top_modules(paths: list[Path]) -> set[str]:
    """Top-level names of every absolute import in `paths`."""
    names = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names


def dependency_keys(modules: set[str], package: str) -> set[str]:
    """The package.xml keys that provide `modules` (the standard library, the package
    itself, its test helper modules and the optional extras need none; a ROS package's key is
    its module's name)."""
    local = {package, '__future__'} | {path.stem for path in modules_of_tests(package)}
    outside = {name for name in modules if name not in sys.stdlib_module_names
               and name not in local | OPTIONAL_EXTRAS}
    return {ROSDEP_KEYS.get(name, name) for name in outside}


def manifest(package: str) -> dict[str, set[str]]:
    """The dependency keys of `package`'s package.xml by tag."""
    root = ElementTree.parse(SRC / package / 'package.xml').getroot()
    tags: dict[str, set[str]] = {}
    for element in root:
        tags.setdefault(element.tag, set()).add((element.text or '').strip())
    return tags


def code_files(package: str) -> list[Path]:
    """The package's modules and its launch files."""
    return sorted([*(SRC / package / package).rglob('*.py'), *(SRC / package).glob('launch/*.py')])


def modules_of_tests(package: str) -> list[Path]:
    return sorted((SRC / package / 'test').rglob('*.py'))


@pytest.mark.parametrize('package', PACKAGES)
def test_every_import_of_the_code_is_an_exec_depend(package):
    declared = manifest(package)
    runtime = declared.get('exec_depend', set()) | declared.get('depend', set())
    needed = dependency_keys(imported_top_modules(code_files(package)), package)
    assert needed - runtime == set(), f'{package}/package.xml lacks these exec_depend'
    assert runtime - needed == set(), f'{package}/package.xml declares what no module imports'


@pytest.mark.parametrize('package', PACKAGES)
def test_every_import_of_the_tests_is_declared(package):
    declared = manifest(package)
    everything = set().union(*(declared.get(tag, set()) for tag in
                               ('exec_depend', 'depend', 'test_depend')))
    needed = dependency_keys(imported_top_modules(modules_of_tests(package)), package)
    assert needed - everything == set(), f'{package}/package.xml lacks these test_depend'


def test_the_dependencies_are_the_rosdep_keys_the_issue_tracker_names():
    # The PyPI-only modules have rosdep keys of the '-pip' kind; a misspelt key is caught
    # here rather than by a user's failing `rosdep install`.
    assert ROSDEP_KEYS['pybullet'] in manifest('poke_sim_bridge')['exec_depend']
    assert ROSDEP_KEYS['rosbags'] in manifest('poke_planner')['exec_depend']


@pytest.mark.parametrize('package', PACKAGES)
def test_setup_py_has_no_deprecated_arguments_and_no_outside_data(package):
    text = (SRC / package / 'setup.py').read_text()
    assert 'tests_require' not in text
    assert '../' not in text, 'data files must come from inside the package'
    assert (SRC / package / 'config').is_dir()
