"""The PokeRRT stack for `ros2 launch poke_planner poke_stack.launch.py`.

    ros2 launch poke_planner poke_stack.launch.py scenario:=s3 planner:=informed_pokerrt \
        record:=true bag:=runs/my-run-s3/bag use_sim_time:=true

Starts sim_bridge_node, planner_node, executor_node and, with `record:=true`, recorder_node,
with the parameter files installed in each package's share/<pkg>/config. The node list, their
executables, parameter files and parameters come from `poke_planner.tools.stack_session.
stack_nodes`, the list `make demo`, the stack benchmark and the tests start through the
project's own launcher, so both ways start the same stack.

Arguments: `scenario` (a name s1..s6 or a scenario file), `planner` (a name of the planning
registry), `record` (true/false) and `bag` (the bag directory, which must not exist yet),
`use_sim_time` (the nodes other than the sim bridge follow the sim bridge's /clock),
`real_time_factor` (the sim bridge's pace: 1 like the hardware, 0 as fast as possible) and
`disturbance_seed` (empty: no disturbance; a number: the sim bridge's disturbance model with
that seed).
"""
from __future__ import annotations

import time

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch_ros.actions import Node

from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.tools.launcher import PLANNER
from poke_planner.tools.stack_session import stack_nodes

ARGUMENTS = {
    'scenario': ('s3', "scenario: 's1'..'s6' or a scenario file path"),
    'planner': ('informed_pokerrt', "planner_node's planner: 'informed_pokerrt' or 'pokerrt'"),
    'record': ('false', 'true: record the run with recorder_node into `bag`'),
    'bag': ('', 'bag directory for record:=true (default bags/<date>-<scenario>/bag)'),
    'use_sim_time': ('true', 'the nodes follow the sim bridge\'s /clock'),
    'real_time_factor': ('1.0', 'simulated seconds per wall-clock second during strikes'),
    'disturbance_seed': ('', "empty: the nominal world; a seed: the sim bridge's disturbance"),
}
"""Launch arguments: default and description."""

TRUE_WORDS = ('true', '1', 'yes')


def launch_nodes(arguments: dict[str, str]) -> list[Node]:
    """The stack's Node actions for resolved launch arguments."""
    scenario = load_scenario(arguments['scenario'])
    bag = None
    if arguments['record'].lower() in TRUE_WORDS:
        bag = arguments['bag'] or f"bags/{time.strftime('%Y%m%d-%H%M%S')}-{scenario.name}/bag"
    seed = arguments['disturbance_seed']
    specs = stack_nodes(scenario, float(arguments['real_time_factor']),
                        int(seed) if seed else None, bag,
                        {PLANNER: {'planner': arguments['planner']}},
                        use_sim_time=arguments['use_sim_time'].lower() in TRUE_WORDS)
    return [Node(package=spec.package, executable=spec.executable, name=spec.executable,
                 output='screen', parameters=[*spec.params_files, spec.parameters])
            for spec in specs]


def _nodes(context, *args, **kwargs) -> list[Node]:
    return launch_nodes({name: context.launch_configurations[name] for name in ARGUMENTS})


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, (default, description) in ARGUMENTS.items()),
        OpaqueFunction(function=_nodes),
    ])
