"""Small hand-built scenarios for the simulator tests, independent of config/ tuning."""
import math

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import Box, GoalRegion, ObjectSpec, Robot, Scenario, Table

BOX_SIZE = (0.09, 0.14, 0.05)
START = PlanarPose(0.50, 0.0, 0.0)


def make_scenario(obstacles: tuple[Box, ...] = (), table: Table | None = None) -> Scenario:
    return Scenario(
        name='test', description='simulator test world',
        table=table or Table(0.15, 1.35, -0.5, 0.5, friction=1.0),
        robots=(Robot('robot1', (0.0, 0.0, 0.0)), Robot('robot2', (1.5, 0.0, math.pi))),
        object=ObjectSpec(BOX_SIZE, 0.087, 0.3, START),
        goal=GoalRegion((0.8, 0.1), 0.05), obstacles=obstacles)
