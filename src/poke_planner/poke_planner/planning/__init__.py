"""The ROS-free planning library, and its registry: every planner by name.

Adding a planner is one module in this package (a `base.Planner` subclass) and one line in
`PLANNERS`. The registry sits above the planners, so `base` never names an implementation;
planner_node's `planner` parameter takes its choices from here (those that plan pokes), the
benchmarks take any.

Every planner is listed, also those that need an optional package that is not installed
(OMPL's, `requirements-ompl.txt`): the choices are the same on every install, and asking for
such a planner fails with `PlannerUnavailable`, saying what to install, rather than with
"unknown planner".
"""
from __future__ import annotations

from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.settings import SettingError
from poke_planner.planning.base import Planner
from poke_planner.planning.informed_pokerrt import InformedPokeRRT
from poke_planner.planning.low_impulse import LowImpulsePokeRRT, LowImpulsePokeRRTStar
from poke_planner.planning.ompl_control import OMPLEST, OMPLKPIECE1, OMPLRRT
from poke_planner.planning.pick_and_place import PickAndPlace
from poke_planner.planning.pokerrt import PokeRRT
from poke_planner.planning.pokerrt_star import PokeRRTStar
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.push import TwoLevelPush
from poke_planner.planning.settings import PlannerSettings

PLANNERS: dict[str, type[Planner]] = {planner.name: planner for planner in (
    PokeRRT,
    PokeRRTStar,
    InformedPokeRRT,
    OMPLRRT,
    OMPLKPIECE1,
    OMPLEST,
    LowImpulsePokeRRT,
    LowImpulsePokeRRTStar,
    PickAndPlace,
    TwoLevelPush,
)}
"""Planner classes by the name users choose them with (each class's `name`)."""

DEFAULT_PLANNER = 'informed_pokerrt'


class PlannerUnavailable(SettingError):
    """A planner that cannot be built here: an optional package it needs is missing. A setting
    error to the nodes: one cannot start with it."""


def planner_names() -> tuple[str, ...]:
    return tuple(sorted(PLANNERS))


def check_planner(name: str) -> None:
    """Raise ValueError if no planner is called `name`, PlannerUnavailable if it cannot be
    built here (with what to install)."""
    if name not in PLANNERS:
        raise ValueError(f'unknown planner {name!r}; choose one of {", ".join(planner_names())}')
    reason = PLANNERS[name].unavailable()
    if reason is not None:
        raise PlannerUnavailable(reason)


def make_planner(name: str, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> Planner:
    """The planner called `name` for `scenario`, with forward models from `propagators`."""
    check_planner(name)
    return PLANNERS[name](scenario, propagators, settings)
