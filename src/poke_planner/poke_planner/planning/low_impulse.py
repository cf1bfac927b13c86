"""Low-impulse PokeRRT and PokeRRT* (the journal's low-impulse rows): strikes of at most 0.2 m/s.

The journal caps the strike speed at 0.2 m/s to show what slow, gentle pokes cost. The
variants are the same searches with their speed range replaced, whatever speeds they are
configured with: strikes between LOW_IMPULSE_SPEED_MIN and LOW_IMPULSE_SPEED_MAX.

Why 0.1 m/s at the bottom (measured on the 87 g box, centred strikes): a strike slides the
box 2.3 cm at 0.1 m/s and 2.8 cm at 0.2 m/s, but only 0.7 cm at 0.05 m/s, most of which is
the strike's 1 cm follow-through pushing it; below 0.1 m/s a poke hardly travels, so the
range keeps the slowest strikes that still slide. The longest slide at 0.2 m/s is 3.8 cm
(the 112 g box of S4), so `max_slide` is capped at LOW_IMPULSE_MAX_SLIDE: a goal farther
than the reach plus that is refused at once as INVALID_GOAL.
"""
from __future__ import annotations

import dataclasses

from poke_planner.planning.pokerrt import PokeRRT
from poke_planner.planning.pokerrt_star import PokeRRTStar
from poke_planner.planning.settings import PlannerSettings

LOW_IMPULSE_SPEED_MAX = 0.2
"""m/s: the journal's cap on the end-effector speed of a low-impulse strike."""
LOW_IMPULSE_SPEED_MIN = 0.1
"""m/s: the slowest low-impulse strike (see the module docstring)."""
LOW_IMPULSE_MAX_SLIDE = 0.05
"""m: farthest a low-impulse poke slides the object, with a margin over the 3.8 cm measured."""


def low_impulse(settings: PlannerSettings) -> PlannerSettings:
    """`settings` with the low-impulse speed range and slide."""
    return dataclasses.replace(settings, speed_min=LOW_IMPULSE_SPEED_MIN,
                               speed_max=LOW_IMPULSE_SPEED_MAX,
                               max_slide=min(settings.max_slide, LOW_IMPULSE_MAX_SLIDE))


class LowImpulse:
    """Mixin: the planner's settings are always low-impulse, also when they are replaced
    after construction (planner_node sets them before every request)."""

    _settings: PlannerSettings

    @property
    def settings(self) -> PlannerSettings:
        return self._settings

    @settings.setter
    def settings(self, value: PlannerSettings) -> None:
        self._settings = low_impulse(value)


class LowImpulsePokeRRT(LowImpulse, PokeRRT):
    name = 'low_impulse_pokerrt'


class LowImpulsePokeRRTStar(LowImpulse, PokeRRTStar):
    name = 'low_impulse_pokerrt_star'
