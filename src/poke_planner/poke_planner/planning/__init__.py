"""The ROS-free planning library, and its registry: every planner by name.

Adding a planner is one module in this package (a `base.Planner` subclass) and one line in
`PLANNERS`. The registry sits above the planners, so `base` never names an implementation;
planner_node's `planner` parameter takes its choices from here.
"""
from __future__ import annotations

from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.base import Planner
from poke_planner.planning.low_impulse import LowImpulsePokeRRT, LowImpulsePokeRRTStar
from poke_planner.planning.pokerrt import PokeRRT
from poke_planner.planning.pokerrt_star import PokeRRTStar
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.settings import PlannerSettings

PLANNERS: dict[str, type[Planner]] = {planner.name: planner for planner in (
    PokeRRT,
    PokeRRTStar,
    LowImpulsePokeRRT,
    LowImpulsePokeRRTStar,
)}
"""Planner classes by the name users choose them with (each class's `name`)."""

DEFAULT_PLANNER = 'pokerrt_star'


def planner_names() -> tuple[str, ...]:
    return tuple(sorted(PLANNERS))


def make_planner(name: str, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> Planner:
    """The planner called `name` for `scenario`, with forward models from `propagators`."""
    if name not in PLANNERS:
        raise ValueError(f'unknown planner {name!r}; choose one of {", ".join(planner_names())}')
    return PLANNERS[name](scenario, propagators, settings)
