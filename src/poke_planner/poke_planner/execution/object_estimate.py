"""The object's friction and mass, learnt from the pokes the arm has executed.

The planner's forward model needs the object's friction and mass, which a lab never knows
exactly. After every executed poke, `ObjectEstimator` re-simulates that poke (as sent, from
the pose the object was observed at) under each candidate of a grid of (friction, mass)
around the nominal object, and weighs the candidate by how well it explains where the
object was observed to come to rest: a Gaussian in the position and yaw errors, wide enough
for the tracker noise at both ends of the poke and the simulator's own scatter, with a floor
(`outlier_sigmas`): the simulator cannot reproduce every poke (a friction that varies over the
table, a grazing contact), and a candidate that explains one poke badly loses to a better
one, but is never ruled out for good by it. The poke is re-simulated as it was executed, the
object followed through any contact with an obstacle to rest (`Propagator.replay`); a
candidate under which the arm hits something or the object is lost explains an object seen
at rest on the table no better than the floor. The grid starts from a Gaussian prior around
nominal, so one poke moves the estimate only as far as it is informative. The posterior's
mean and standard deviation are the estimate.

A slide's length depends on friction much more than on mass (the arm drives the strike at a
set speed whatever the object weighs): by default only the friction is estimated (one mass
candidate, the nominal one, reported with the prior's spread).

The simulator is reached only through a `Propagator` whose object dynamics can be set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import Action, PlanarPose, wrap_angle
from poke_interfaces_py.settings import check_settings, setting
from poke_planner.planning.propagator import Propagator


@dataclass(frozen=True)
class EstimatorSettings:
    """The grid of candidate objects, the prior over it and the observation noise."""

    friction_span: float = setting(
        0.6, 'candidate frictions span nominal x (1 +- this)', 0.0, 0.9)
    friction_steps: int = setting(25, 'candidate frictions on that span', 1, 201)
    mass_span: float = setting(0.4, 'candidate masses span nominal x (1 +- this)', 0.0, 0.9)
    mass_steps: int = setting(1, 'candidate masses on that span', 1, 51)
    prior_sigma: float = setting(
        0.3, 'relative standard deviation of the prior around the nominal friction and mass',
        0.01, 10.0)
    position_sigma_m: float = setting(
        0.01, 'spread (m) of an observed resting position around the simulated one',
        0.0001, 1.0)
    yaw_sigma_rad: float = setting(
        0.08, 'spread (rad) of an observed resting yaw around the simulated one', 0.001, 3.2)
    outlier_sigmas: float = setting(
        5.0, 'no candidate explains a poke worse than one this many spreads off', 1.0, 100.0)

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class ObjectEstimate:
    """Posterior mean and standard deviation of the object's friction and mass (absolute),
    after `pokes` informative pokes."""

    friction: float
    friction_std: float
    mass: float
    mass_std: float
    pokes: int = 0

    def status_values(self) -> dict[str, float]:
        """The executor status keys (SPEC §5)."""
        return {'friction_estimate': self.friction, 'friction_estimate_std': self.friction_std,
                'mass_estimate': self.mass, 'mass_estimate_std': self.mass_std}


class ObjectEstimator:
    """A grid posterior over the object's (friction, mass), updated poke by poke."""

    def __init__(self, friction: float, mass: float, propagator: Propagator,
                 settings: EstimatorSettings = EstimatorSettings()) -> None:
        self.settings = settings
        self.nominal = (friction, mass)
        self._propagator = propagator
        s = settings
        friction_scales = _scales(s.friction_span, s.friction_steps)
        mass_scales = _scales(s.mass_span, s.mass_steps)
        f, m = np.meshgrid(friction_scales, mass_scales, indexing='ij')
        self._frictions, self._masses = (friction * f).ravel(), (mass * m).ravel()
        self._prior = -0.5 * (((f - 1.0) ** 2 + (m - 1.0) ** 2) / s.prior_sigma ** 2).ravel()
        self._log_posterior = self._prior.copy()
        self._pokes = 0

    def reset(self) -> ObjectEstimate:
        """Forget the pokes seen so far (a new goal: the object may have been swapped)."""
        self._log_posterior, self._pokes = self._prior.copy(), 0
        return self.estimate()

    def estimate(self) -> ObjectEstimate:
        """The posterior's mean and spread; a quantity with a single candidate (the mass, by
        default) is not estimated: its nominal value, with the prior's spread."""
        weights = self._weights()
        (friction, friction_std), (mass, mass_std) = (
            self._moments(weights, values, nominal, steps) for values, nominal, steps in (
                (self._frictions, self.nominal[0], self.settings.friction_steps),
                (self._masses, self.nominal[1], self.settings.mass_steps)))
        return ObjectEstimate(friction, friction_std, mass, mass_std, self._pokes)

    def _moments(self, weights: np.ndarray, values: np.ndarray, nominal: float,
                 steps: int) -> tuple[float, float]:
        if steps == 1:
            return nominal, self.settings.prior_sigma * nominal
        mean = float(weights @ values)
        return mean, math.sqrt(max(0.0, float(weights @ values ** 2) - mean ** 2))

    def planning_model(self, step: float) -> dict[str, float]:
        """What the planner is given (planner_node's parameters, SPEC §5): the estimated
        friction and mass rounded to multiples of `step` times nominal, and their spread. A
        planner's object models (informed PokeRRT's data set) are built per object and cached, so
        values on a coarse lattice are reused from goal to goal instead of rebuilt for every
        small change of the estimate."""
        estimate = self.estimate()
        friction, mass = (nominal * step * round(value / (nominal * step)) for value, nominal
                          in zip((estimate.friction, estimate.mass), self.nominal))
        return {'object_friction': friction, 'object_mass': mass,
                'object_friction_std': estimate.friction_std,
                'object_mass_std': estimate.mass_std}

    def update(self, start: PlanarPose, action: Action,
               observed: PlanarPose) -> ObjectEstimate:
        """Weigh every candidate by how well it explains `action` from `start` ending at rest at
        `observed`. A poke the model cannot simulate from `start` (its arm cannot make it
        there, or every candidate loses the object) teaches nothing and is ignored."""
        s = self.settings
        floor = -0.5 * s.outlier_sigmas ** 2
        log_likelihood = np.full(len(self._frictions), floor)
        informative = False
        for i, (friction, mass) in enumerate(zip(self._frictions, self._masses)):
            self._propagator.set_object_dynamics(float(friction), float(mass))
            outcome = self._propagator.replay(start, action)
            if outcome.fault is not None:  # infeasible, the arm hit something, object lost
                continue
            informative = True
            end = outcome.final_pose
            position = math.hypot(end.x - observed.x, end.y - observed.y)
            yaw = wrap_angle(end.yaw - observed.yaw)
            log_likelihood[i] = max(floor, -0.5 * ((position / s.position_sigma_m) ** 2
                                                   + (yaw / s.yaw_sigma_rad) ** 2))
        if informative:
            self._log_posterior = self._log_posterior + log_likelihood
            self._pokes += 1
        return self.estimate()

    def _weights(self) -> np.ndarray:
        weights = np.exp(self._log_posterior - self._log_posterior.max())
        return weights / weights.sum()


def _scales(span: float, steps: int) -> np.ndarray:
    """`steps` factors evenly over 1 +- `span` (just 1 for a single step: the nominal value)."""
    return np.linspace(1.0 - span, 1.0 + span, steps) if steps > 1 else np.ones(1)
