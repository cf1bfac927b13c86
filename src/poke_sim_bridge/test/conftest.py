"""Fixtures of the simulator tests."""
import pytest

from poke_sim_bridge.poke import PokeSimulator
from poke_sim_bridge.world import PokeWorld

from sim_test_worlds import make_scenario


@pytest.fixture(scope='module')
def simulator():
    with PokeWorld(make_scenario()) as world:
        yield PokeSimulator(world)
