"""Declaring a node's settings as ROS parameters, the same way in every node.

Each field of a settings dataclass (`poke_interfaces_py.settings`) becomes a parameter whose
descriptor carries its description, its type, its range (`ros2 param describe` shows them)
and read_only. The value given at start-up (a parameter file, `-p`, `parameter_overrides`)
is checked by the setting's one rule before the typed descriptor is applied, so a wrong type
or an out-of-range value always fails the same way: `SettingError` naming the parameter,
which every node's `main()` logs as 'cannot start: …' before it exits with code 1.

A setting with read_only false may change while the node runs, through the standard
parameter services (`ros2 param set`), once the node calls `accept_run_time_changes`: rclpy
refuses a read-only parameter, a wrong type or a value out of range with a reason, an
integer for a number setting is taken as that number (the start-up rule), and the node reads
the value it uses next with `current_settings`. Each descriptor's description ends by saying
which of the two kinds the parameter is.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from poke_interfaces_py.settings import SettingError, SettingSpec, setting_specs

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
          list: ParameterType.PARAMETER_STRING_ARRAY}


def descriptor(spec: SettingSpec) -> ParameterDescriptor:
    """The typed descriptor of a setting, with its range and read-only flag."""
    kind = 'read-only: fixed at start-up' if spec.read_only else \
        'settable at run time: applies from the next request'
    result = ParameterDescriptor(description=f'{spec.description} ({kind})',
                                 type=_TYPES[spec.kind], read_only=spec.read_only)
    if spec.low is not None and spec.kind is float:
        result.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                          to_value=float(spec.high))]
    elif spec.low is not None:
        result.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high))]
    return result


def declare_parameters(node: Node, specs: Iterable[SettingSpec]) -> dict[str, Any]:
    """Declare every setting of `specs` on `node` and return the checked values by name."""
    values = {}
    for spec in specs:
        # Declared untyped first, so that the one rule (not rclpy's own type check) judges
        # the given value; then the typed descriptor goes on with the checked value.
        untyped = ParameterDescriptor(description=spec.description, dynamic_typing=True)
        given = node.declare_parameter(spec.name, spec.default, untyped).value
        value = spec.check(given)
        node.set_descriptor(spec.name, descriptor(spec),
                            Parameter(spec.name, value=value).get_parameter_value())
        values[spec.name] = value
    return values


def declare_settings(node: Node, settings_type: type, prefix: str = '') -> Any:
    """The settings dataclass `settings_type` built from `node`'s parameters, whose names are
    its field names after `prefix`."""
    values = declare_parameters(node, setting_specs(settings_type, prefix))
    return settings_type(**{name[len(prefix):]: value for name, value in values.items()})


def accept_run_time_changes(node: Node, specs: Iterable[SettingSpec]) -> None:
    """Let the settable ones of `specs` (read_only false) change through the parameter
    services, each checked by its setting's rule; an integer for a number setting becomes
    that number before rclpy's type check."""
    settable = {spec.name: spec for spec in specs if not spec.read_only}

    def as_declared(parameters: list[Parameter]) -> list[Parameter]:
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.name in settable and settable[p.name].kind is float
                and p.type_ is Parameter.Type.INTEGER else p for p in parameters]

    def check(parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            if parameter.name in settable:
                try:
                    settable[parameter.name].check(parameter.value)
                except SettingError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_pre_set_parameters_callback(as_declared)
    node.add_on_set_parameters_callback(check)


def current_settings(node: Node, settings_type: type, prefix: str = '') -> Any:
    """The settings dataclass `settings_type` from `node`'s parameters as they are now (the
    run-time ones as last set)."""
    return settings_type(**{spec.name[len(prefix):]: node.get_parameter(spec.name).value
                            for spec in setting_specs(settings_type, prefix)})
