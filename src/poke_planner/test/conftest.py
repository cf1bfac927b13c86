import pytest


@pytest.fixture(autouse=True, scope='session')
def poke_dataset_cache(tmp_path_factory):
    """Keep informed PokeRRT's random-poke cache inside the test run."""
    mp = pytest.MonkeyPatch()
    mp.setenv('POKERRT_CACHE_DIR', str(tmp_path_factory.mktemp('pokerrt-cache')))
    yield
    mp.undo()
