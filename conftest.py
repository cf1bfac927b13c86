"""Workspace-wide test rules: every test is either `unit` or `stack` (pytest.ini), never both,
so that `pytest -m unit` and `pytest -m stack` together run the whole suite."""
from __future__ import annotations

import pytest

KINDS = ('unit', 'stack')


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    unmarked = [item.nodeid for item in items
                if sum(item.get_closest_marker(kind) is not None for kind in KINDS) != 1]
    if unmarked:
        raise pytest.UsageError('tests need exactly one of the markers '
                                f"{', '.join(KINDS)}: {', '.join(unmarked)}")
