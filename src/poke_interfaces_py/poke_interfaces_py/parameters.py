"""Declaring a node's settings as ROS parameters, the same way in every node.

Each field of a settings dataclass (`poke_interfaces_py.settings`) becomes a parameter whose
descriptor carries its description, its type, its range (`ros2 param describe` shows them)
and read_only. The value given at start-up (a parameter file, `-p`, `parameter_overrides`)
is checked by the setting's one rule before the typed descriptor is applied, so a wrong type
or an out-of-range value always fails the same way: `SettingError` naming the parameter,
which every node's `main()` logs as 'cannot start: …' before it exits with code 1.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from poke_interfaces_py.settings import SettingSpec, setting_specs

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
          list: ParameterType.PARAMETER_STRING_ARRAY}


def descriptor(spec: SettingSpec) -> ParameterDescriptor:
    """The typed descriptor of a setting, with its range and read-only flag."""
    result = ParameterDescriptor(description=spec.description, type=_TYPES[spec.kind],
                                 read_only=spec.read_only)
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
