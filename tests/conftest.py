"""Fixtures of the workspace-level tests: installed nodes and the stack client in their domain.

The stacks run the installed executables as separate processes (`launcher.Stack`) with the
parameter files of each package's config/ plus test overrides, each in a DDS domain of its own, and the
tests talk to them through `tools.stack_client.StackClient`, the client `make demo` and
`make bench-stack` use: every wait spins the client until a condition holds, with a
deadline, and raises StackError (failing the test, with the node logs) when it does not or
when a process of the stack dies.

- `stack` (module scope): scenario s1, shared by a module's tests; a test that needs the
  world at the scenario start calls `reset_sim()` first.
- `start_stack(**options)`: a stack of the test's own (another scenario, the disturbance
  model on), stopped at the end of the test.
- `start_nodes(specs)`: any set of nodes (one sim bridge, say) with a client.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.tools.launcher import (
    EXECUTOR, PLANNER, RECORDER, SIM_BRIDGE, NodeSpec, Stack,
)
from poke_planner.tools.stack_client import StackClient
from poke_planner.tools.stack_session import params_file


def node_specs(scenario: str, sim: dict[str, Any], planner: dict[str, Any],
               executor: dict[str, Any]) -> dict[str, NodeSpec]:
    """The stack's nodes with the packages' config/ files and the tests' defaults plus overrides.

    Defaults: strikes as fast as the physics runs, a 60 s planning budget, a 3 s driver
    timeout (so a dead sim bridge is noticed quickly), and planner and executor on the sim
    bridge's /clock (`use_sim_time`), as `make demo` and `make bench-stack` run them.
    """
    return {
        SIM_BRIDGE: NodeSpec('poke_sim_bridge', SIM_BRIDGE,
                             [str(params_file('poke_sim_bridge', 'sim_bridge'))],
                             {'scenario': scenario, 'real_time_factor': 0.0, **sim}),
        PLANNER: NodeSpec('poke_planner', PLANNER, [str(params_file('poke_planner', 'planner'))],
                          {'scenario': scenario, 'time_budget_s': 60.0, 'use_sim_time': True,
                           **planner}),
        EXECUTOR: NodeSpec('poke_planner', EXECUTOR,
                           [str(params_file('poke_planner', 'executor'))],
                           {'driver_timeout_s': 3.0, 'use_sim_time': True, **executor}),
    }


def start_client(log_dir: Path, specs: dict[str, NodeSpec], scenario: str = 's1') -> StackClient:
    """Start `specs` (name -> node) in a domain of their own; their client, once all is up."""
    stack = Stack(log_dir)  # in a domain of its own (launcher.reserve_domain_id)
    try:
        for name, spec in specs.items():
            stack.start(spec, name)
        client = StackClient(stack, load_scenario(scenario))
    except BaseException:
        stack.stop_all()
        raise
    try:
        client.wait_ready()
    except BaseException:
        close(client)
        raise
    return client


def close(client: StackClient) -> None:
    """Stop the recorder first (its bag gets closed), then the client and the rest."""
    if RECORDER in client.stack.processes:
        client.stop_recorder()
    client.close()
    client.stack.stop_all()


def start_test_stack(log_dir: Path, scenario: str = 's1', sim: dict[str, Any] | None = None,
                     planner: dict[str, Any] | None = None,
                     executor: dict[str, Any] | None = None) -> StackClient:
    """The whole stack of `scenario` with the tests' defaults plus overrides."""
    return start_client(log_dir, node_specs(scenario, sim or {}, planner or {}, executor or {}),
                        scenario)


@pytest.fixture(scope='session', autouse=True)
def ros_environment() -> Iterator[None]:
    """Localhost discovery for the client (read by the rmw when a context starts), set before
    any stack or context exists."""
    patch = pytest.MonkeyPatch()
    patch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    yield
    patch.undo()


@pytest.fixture(scope='module')
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[StackClient]:
    """The s1 stack shared by the tests of a module."""
    client = start_test_stack(tmp_path_factory.mktemp('stack-s1'))
    yield client
    close(client)


@pytest.fixture
def start_stack(tmp_path: Path) -> Iterator[Callable[..., StackClient]]:
    """Start a stack of the test's own: `start_stack(scenario=..., sim=..., executor=...)`."""
    started: list[StackClient] = []

    def start(**options: Any) -> StackClient:
        started.append(start_test_stack(tmp_path / f'stack-{len(started)}', **options))
        return started[-1]

    yield start
    for client in started:
        close(client)


@pytest.fixture
def start_nodes(tmp_path: Path) -> Iterator[Callable[..., StackClient]]:
    """Start some nodes of the test's own with a client: `start_nodes({name: NodeSpec})`."""
    started: list[StackClient] = []

    def start(specs: dict[str, NodeSpec], scenario: str = 's1') -> StackClient:
        started.append(start_client(tmp_path / f'nodes-{len(started)}', specs, scenario))
        return started[-1]

    yield start
    for client in started:
        close(client)
