"""Workspace-wide test rules: every test is either `unit` or `stack` (pytest.ini), never both,
so that `pytest -m unit` and `pytest -m stack` together run the whole suite; and one
informed PokeRRT model cache for the whole run."""
from __future__ import annotations

from collections.abc import Iterator

import pytest

KINDS = ('unit', 'stack')


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    unmarked = [item.nodeid for item in items
                if sum(item.get_closest_marker(kind) is not None for kind in KINDS) != 1]
    if unmarked:
        raise pytest.UsageError('tests need exactly one of the markers '
                                f"{', '.join(KINDS)}: {', '.join(unmarked)}")


@pytest.fixture(scope='session', autouse=True)
def poke_model_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Informed PokeRRT's model cache (data sets, strike speed maps) inside the test run, one
    for every test and stack node of it, set before any planner exists: a cold strike speed
    map alone takes 5-12 s on two cores, and a second cache would build every model again."""
    patch = pytest.MonkeyPatch()
    patch.setenv('POKERRT_CACHE_DIR', str(tmp_path_factory.mktemp('pokerrt-cache')))
    yield
    patch.undo()
