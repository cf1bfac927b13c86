"""Node settings as dataclasses whose fields carry a description and a range (ROS-free).

Every node's parameters are the fields of a frozen dataclass built with `setting(...)`; the
dataclass is what the libraries take, and `parameters.declare_parameters` turns its fields
into ROS parameters with descriptors. One rule for every node and every field:
- a float setting also takes an integer (`-p time_budget_s:=30` is 30.0); an integer setting
  takes only integers; bool, string and string-list settings only their own type;
- a number outside its range [low, high] (both included) is refused;
- a refused value raises `SettingError`, whose text names the setting and what it allows.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any

SettingValue = bool | int | float | str | list[str]

_NOUNS = {bool: 'true or false', int: 'an integer', float: 'a number', str: 'a string',
          list: 'a list of strings'}


class SettingError(ValueError):
    """A setting value that is not allowed; the text names the setting."""


@dataclass(frozen=True)
class SettingSpec:
    """One setting: name, default, description, and for numbers the allowed range."""

    name: str
    default: SettingValue
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = True

    @property
    def kind(self) -> type:
        return type(self.default)

    def allowed(self) -> str:
        """What the setting takes, in words: '… in [low, high]' for a number with a range."""
        noun = _NOUNS[self.kind]
        return noun if self.low is None else f'{noun} in {self._range()}'

    def _range(self) -> str:
        if self.kind is int:
            return f'[{int(self.low)}, {int(self.high)}]'
        return f'[{self.low:g}, {self.high:g}]'

    def check(self, value: Any) -> SettingValue:
        """`value` as this setting's type, or SettingError saying what is allowed."""
        kind = self.kind
        if kind is float and isinstance(value, numbers.Real) and not isinstance(value, bool):
            value = float(value)
            if math.isnan(value):
                raise SettingError(f'parameter {self.name!r} must be {self.allowed()}, got nan')
        elif kind is list:
            if not (isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)):
                raise SettingError(f'parameter {self.name!r} must be {_NOUNS[list]}, '
                                   f'got {value!r}')
            value = list(value)
        elif type(value) is not kind:
            raise SettingError(f'parameter {self.name!r} must be {_NOUNS[kind]}, got {value!r}')
        if self.low is not None and not (self.low <= value <= self.high):
            raise SettingError(f'parameter {self.name!r} out of range: {self.name} must be in '
                               f'{self._range()}, got {value!r}')
        return value


def setting(default: SettingValue, description: str, low: float | None = None,
            high: float | None = None, read_only: bool = True) -> Any:
    """A dataclass field that is also a node parameter (see the module docstring)."""
    if (low is None) != (high is None):
        raise ValueError('a range needs both bounds')
    factory = {'default_factory': lambda: list(default)} if isinstance(default, list) else \
        {'default': default}
    return dataclasses.field(**factory, metadata={
        'description': description, 'range': (low, high), 'read_only': read_only})


def setting_specs(settings_type: type, prefix: str = '') -> tuple[SettingSpec, ...]:
    """The specs of a settings dataclass's fields, in declaration order, each name after
    `prefix` (e.g. 'disturbance.')."""
    specs = []
    for f in dataclasses.fields(settings_type):
        default = f.default_factory() if f.default is dataclasses.MISSING else f.default
        low, high = f.metadata['range']
        specs.append(SettingSpec(prefix + f.name, default, f.metadata['description'], low, high,
                                 f.metadata['read_only']))
    return tuple(specs)


def check_settings(settings: object) -> None:
    """SettingError for the first field of a settings dataclass outside its type or range."""
    for spec in setting_specs(type(settings)):
        spec.check(getattr(settings, spec.name))
