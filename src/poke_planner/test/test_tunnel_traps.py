"""Poses under a tunnel's lintel that no poke moves the object from (planning.tunnel_traps),
and the planners' dead-end check that keeps the tree out of them."""
import math

import pytest

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.planning import make_planner
from poke_planner.planning.models.hand_clearance import HandClearance
from poke_planner.planning.pokerrt import MIN_PROGRESS
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings
from poke_planner.planning.tunnel_traps import TunnelTraps
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

S5 = load_scenario('s5')
BOX = S5.object


@pytest.fixture(scope='module')
def rollouts():
    rollouts = Rollouts(SimPropagator, S5)
    yield rollouts
    rollouts.close()


def traps_of(scenario, rollouts) -> TunnelTraps:
    settings = PlannerSettings()
    return TunnelTraps(scenario, settings, HandClearance(scenario.static_boxes(),
                                                         settings.d_extend),
                       rollouts, MIN_PROGRESS)


def test_a_box_on_the_lintels_centre_line_is_trapped_one_beside_it_is_not(rollouts):
    traps = traps_of(S5, rollouts)
    # S5's wall runs along x at y = 0; its tunnel spans x 0.40-0.60.
    for trapped in (PlanarPose(0.508, 0.001, 0.0), PlanarPose(0.50, 0.0, math.pi / 4),
                    PlanarPose(0.50, 0.0, math.pi / 2)):
        assert traps.traps(trapped), trapped
    # Across the wall (yaw 0), 2 cm off its centre line: a strike along the wall's normal
    # still clears the lintel.
    beside = PlanarPose(0.50, 0.02, 0.0)
    assert traps.near(beside) and not traps.traps(beside)
    # Clear of the lintel: never simulated.
    away = PlanarPose(0.50, -0.20, 0.0)
    assert not traps.near(away) and not traps.traps(away)


def test_a_table_without_a_tunnel_has_no_traps(rollouts):
    s1 = load_scenario('s1')
    traps = traps_of(s1, rollouts)
    assert not traps.near(s1.object.start)
    assert not traps.traps(s1.object.start)


def test_a_poke_that_leaves_the_box_in_a_trap_is_a_dead_end():
    planner = make_planner('pokerrt', S5, SimPropagator)
    # The box across the wall's axis, 20 cm before it, struck along +y (towards the wall):
    # 0.90 m/s stops it 3.5 cm from the wall's centre line, 0.95 m/s 2 cm from it, in a trap.
    start = PlanarPose(0.50, -0.20, math.pi / 2)
    try:
        def usable(speed: float) -> bool:
            action = face_poke(start, BOX.size, 2, speed, 0.03, BOX.half_height)
            landing = next(planner.rollouts.outcomes([(start, action)])).final_pose
            assert planner.traps.near(landing)
            return planner.usable(start, action, landing, first=True)
        assert usable(0.90)
        assert not usable(0.95)
    finally:
        planner.close()
