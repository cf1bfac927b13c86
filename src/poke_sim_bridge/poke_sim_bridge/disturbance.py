"""A seeded disturbance model: the sim bridge's stand-in for the sim-to-real gap.

The planner predicts pokes with the scenario's nominal object and the executor reads the
object's pose as published. On real hardware the friction and mass differ from their
nominal values and the tracker is noisy. With the disturbance enabled the sim bridge draws
the object's friction and mass once per run around their nominal values and adds noise to
every tracked pose, so executed pokes land away from the prediction and the executor has to
cope, as it would on a real table. The same seed gives the same draws. Two more departures,
off unless asked for: a friction that varies over the table (`FrictionField`: the friction
of a poke is the run's times the field's factor where the object rests when it is struck),
and tracker latency (poses published `pose_latency_s` after they were measured).

Every draw is a normal distribution truncated to ±TRUNCATION standard deviations (tracker
noise does not produce outliers here), and friction and mass never drop below MIN_SCALE
times their nominal value, so both stay positive whatever the sigma.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import PlanarPose, wrap_angle
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.settings import check_settings, setting

TRUNCATION = 2.0
"""Draws stay within this many standard deviations of their mean."""

MIN_SCALE = 0.1
"""Smallest factor a drawn friction or mass may be of its nominal value."""

FIELD_WAVES = 8
"""Plane waves summed into a friction field."""


@dataclass(frozen=True)
class DisturbanceSettings:
    """Whether and how much the sim bridge departs from the nominal scenario.

    `friction_sigma` and `mass_sigma` are relative (0.15 = 15 % of nominal);
    `pose_noise_m` and `pose_noise_rad` are the tracker's noise per axis and in yaw.
    """

    enabled: bool = setting(
        False, 'draw object friction and mass per run and add noise to tracked poses')
    seed: int = setting(0, 'seed of the disturbance draws', 0, 2**31 - 1)
    friction_sigma: float = setting(
        0.15, 'relative standard deviation of the object friction', 0.0, 10.0)
    mass_sigma: float = setting(0.15, 'relative standard deviation of the object mass',
                                0.0, 10.0)
    pose_noise_m: float = setting(
        0.002, 'standard deviation of tracked x and y (m)', 0.0, 0.05)
    pose_noise_rad: float = setting(0.01, 'standard deviation of tracked yaw (rad)', 0.0, 0.5)
    friction_field: float = setting(
        0.0, 'relative amplitude of a friction that varies over the table (0.1: +-10 %), a '
        'seeded smooth field (enabled only)', 0.0, 0.9)
    friction_field_length_m: float = setting(
        0.2, 'distance (m) over which the friction field goes from its low to its high',
        0.01, 10.0)
    pose_latency_s: float = setting(
        0.0, 'tracker latency: each object pose is published this long (s) after it was '
        'measured (enabled only)', 0.0, 2.0)
    friction_scale: float = setting(
        1.0, 'the object friction is nominal x this before any draw (applies also when the '
        'disturbance is not enabled)', 0.1, 10.0)
    mass_scale: float = setting(
        1.0, 'the object mass is nominal x this before any draw (applies also when the '
        'disturbance is not enabled)', 0.1, 10.0)

    def __post_init__(self) -> None:
        check_settings(self)


DISTURBANCES = {
    'full': {'friction_field': 0.1, 'friction_field_length_m': 0.2, 'pose_latency_s': 0.05},
    'basic': {},
}
"""The benchmarks' disturbances by name: departures from the default settings (`full`: the
per-run draws and tracker noise, plus a friction field of +-10 % over 20 cm and 50 ms of
tracker latency; `basic`: the per-run draws and the noise only)."""


def disturbance_settings(name: str, seed: int) -> DisturbanceSettings:
    """The enabled disturbance called `name` (a key of DISTURBANCES), seeded with `seed`."""
    return DisturbanceSettings(enabled=True, seed=seed, **DISTURBANCES[name])


def generators(settings: DisturbanceSettings) -> tuple[np.random.Generator, np.random.Generator]:
    """Independent generators (per-run draws, pose noise) seeded from `settings.seed`.

    Separate streams keep a run's friction and mass independent of how many poses were
    published before it.
    """
    runs, poses = np.random.SeedSequence(settings.seed).spawn(2)
    return np.random.default_rng(runs), np.random.default_rng(poses)


def perturbed_scenario(scenario: Scenario, settings: DisturbanceSettings,
                       rng: np.random.Generator) -> Scenario:
    """`scenario` with its object's friction and mass scaled by the fixed factors, then drawn
    around that (no draw if disabled)."""
    nominal = scenario.object
    friction = nominal.friction * settings.friction_scale
    mass = nominal.mass * settings.mass_scale
    if settings.enabled:
        friction *= _scale(rng, settings.friction_sigma)
        mass *= _scale(rng, settings.mass_sigma)
    return scenario.with_object_dynamics(friction, mass)


def noisy_pose(pose: PlanarPose, settings: DisturbanceSettings,
               rng: np.random.Generator) -> PlanarPose:
    """`pose` as a noisy tracker reports it (as is if disabled)."""
    if not settings.enabled:
        return pose
    dx, dy = (_truncated_normal(rng, 0.0, settings.pose_noise_m) for _ in range(2))
    dyaw = _truncated_normal(rng, 0.0, settings.pose_noise_rad)
    return PlanarPose(pose.x + dx, pose.y + dy, wrap_angle(pose.yaw + dyaw))


class FrictionField:
    """A seeded smooth factor around 1 over the table: the friction a poke meets where the
    object rests, so that one table has slipperier and stickier patches.

    A sum of FIELD_WAVES plane waves of half-wavelength `length_m` in random directions and
    phases, scaled to unit spread and clipped to +-1, times `amplitude`.
    """

    def __init__(self, amplitude: float, length_m: float, rng: np.random.Generator) -> None:
        self.amplitude = amplitude
        directions = rng.uniform(0.0, 2.0 * math.pi, FIELD_WAVES)
        wavenumber = math.pi / length_m
        self._kx, self._ky = wavenumber * np.cos(directions), wavenumber * np.sin(directions)
        self._phases = rng.uniform(0.0, 2.0 * math.pi, FIELD_WAVES)

    def factor(self, x: float, y: float) -> float:
        waves = np.cos(self._kx * x + self._ky * y + self._phases)
        unit = float(np.clip(math.sqrt(2.0 / FIELD_WAVES) * waves.sum(), -1.0, 1.0))
        return 1.0 + self.amplitude * unit


def draw_run(scenario: Scenario, settings: DisturbanceSettings,
             rng: np.random.Generator) -> tuple[Scenario, FrictionField]:
    """One run's draws from the run generator: its object (`perturbed_scenario`) and its
    friction field (flat, factor 1, unless enabled with an amplitude)."""
    run = perturbed_scenario(scenario, settings, rng)
    amplitude = settings.friction_field if settings.enabled else 0.0
    return run, FrictionField(amplitude, settings.friction_field_length_m, rng)


def run_frictions(scenario: Scenario, settings: DisturbanceSettings, runs: int) -> list[float]:
    """The object friction of the sim bridge's first `runs` runs (its start, then one per
    reset), drawn exactly as it draws them: what a benchmark compares estimates with."""
    rng, _ = generators(settings)
    return [draw_run(scenario, settings, rng)[0].object.friction for _ in range(runs)]


def _scale(rng: np.random.Generator, sigma: float) -> float:
    """A factor around 1 with relative spread `sigma`, at least MIN_SCALE."""
    return _truncated_normal(rng, 1.0, sigma, low=MIN_SCALE)


def _truncated_normal(rng: np.random.Generator, mean: float, sigma: float,
                      low: float = -math.inf) -> float:
    """N(mean, sigma) restricted to mean ± TRUNCATION·sigma and to >= `low`, by rejection."""
    low = max(low, mean - TRUNCATION * sigma)
    high = mean + TRUNCATION * sigma
    while True:
        value = float(rng.normal(mean, sigma))
        if low <= value <= high:
            return value
