"""The one rule every node's settings follow: types, integers for numbers, ranges."""
import math
from dataclasses import dataclass

import pytest

from poke_interfaces_py.settings import (
    SettingError, SettingSpec, check_settings, setting, setting_specs,
)

pytestmark = pytest.mark.unit


@dataclass(frozen=True)
class Sample:
    rate: float = setting(2.0, 'a rate', 0.5, 10.0)
    count: int = setting(3, 'a count', 0, 5)
    name: str = setting('a', 'a name')
    names: list[str] = setting(['x'], 'some names', read_only=False)

    def __post_init__(self) -> None:
        check_settings(self)


def test_specs_follow_the_fields_with_prefix_defaults_and_ranges():
    specs = setting_specs(Sample, 'sample.')
    assert [s.name for s in specs] == ['sample.rate', 'sample.count', 'sample.name',
                                       'sample.names']
    assert specs[0] == SettingSpec('sample.rate', 2.0, 'a rate', 0.5, 10.0, True)
    assert specs[3].default == ['x'] and not specs[3].read_only
    assert Sample().names is not Sample().names  # a list default is never shared


@pytest.mark.parametrize('field, value, message', [
    ('rate', 20.0, "parameter 'rate' out of range: rate must be in [0.5, 10], got 20.0"),
    ('rate', math.nan, "parameter 'rate' must be a number in [0.5, 10], got nan"),
    ('rate', True, "parameter 'rate' must be a number, got True"),
    ('count', 2.0, "parameter 'count' must be an integer, got 2.0"),
    ('count', 6, "parameter 'count' out of range: count must be in [0, 5], got 6"),
    ('name', 3, "parameter 'name' must be a string, got 3"),
    ('names', ['x', 1], "parameter 'names' must be a list of strings, got ['x', 1]"),
])
def test_a_value_outside_the_rule_is_refused_naming_the_setting(field, value, message):
    with pytest.raises(SettingError) as refused:
        Sample(**{field: value})
    assert str(refused.value) == message


def test_a_float_setting_takes_an_integer():
    spec = setting_specs(Sample)[0]
    assert spec.check(4) == 4.0 and isinstance(spec.check(4), float)
    assert Sample(rate=4).rate == 4
