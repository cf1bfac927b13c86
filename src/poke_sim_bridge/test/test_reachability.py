import numpy as np
import pytest

from poke_sim_bridge.reachability import reachable_mask

from sim_test_worlds import make_scenario

pytestmark = pytest.mark.unit


def test_each_robot_reaches_near_its_base_but_not_across_the_table():
    scenario = make_scenario()
    xs = np.array([0.5, 1.0])
    ys = np.array([0.0])
    robot1 = reachable_mask(scenario, 0, xs, ys)
    robot2 = reachable_mask(scenario, 1, xs, ys)
    assert robot1.tolist() == [[True, False]]
    assert robot2.tolist() == [[False, True]]


def test_robot_facing_back_across_the_table_reaches_both_sides_of_its_centre_line():
    scenario = make_scenario()
    mask = reachable_mask(scenario, 1, np.array([1.0]), np.array([-0.2, 0.2]))
    assert mask.tolist() == [[True], [True]]
