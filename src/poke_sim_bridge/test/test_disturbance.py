"""The disturbance model: seeded and repeatable, the identity when disabled, draws in bounds."""
import dataclasses
import math

import pytest

from poke_interfaces_py.domain import PlanarPose
from poke_sim_bridge.disturbance import (
    MIN_SCALE, TRUNCATION, DisturbanceSettings, draw_run, generators, noisy_pose,
    perturbed_scenario, run_frictions,
)

from sim_test_worlds import START, make_scenario

pytestmark = pytest.mark.unit

ON = DisturbanceSettings(enabled=True, seed=7)


def draws(settings: DisturbanceSettings, runs: int = 5) -> list[tuple[float, float]]:
    """(friction, mass) of `runs` consecutive runs, as the sim bridge draws them."""
    rng, _ = generators(settings)
    scenario = make_scenario()
    return [(s.object.friction, s.object.mass)
            for s in (perturbed_scenario(scenario, settings, rng) for _ in range(runs))]


def test_same_seed_draws_same_friction_and_mass_and_runs_differ():
    first, second = draws(ON), draws(ON)
    assert first == second
    assert len(set(first)) == len(first)
    assert draws(DisturbanceSettings(enabled=True, seed=8)) != first


def test_disabled_is_the_identity():
    scenario = make_scenario()
    run_rng, pose_rng = generators(DisturbanceSettings(seed=7))
    assert perturbed_scenario(scenario, DisturbanceSettings(), run_rng) == scenario
    assert noisy_pose(START, DisturbanceSettings(), pose_rng) == START


def test_fixed_scales_apply_with_the_disturbance_off_and_under_its_draws():
    scenario = make_scenario()
    nominal = scenario.object
    scaled = DisturbanceSettings(friction_scale=0.75, mass_scale=1.5)
    run_rng, _ = generators(scaled)
    off = perturbed_scenario(scenario, scaled, run_rng).object
    assert (off.friction, off.mass) == pytest.approx((0.75 * nominal.friction, 1.5 * nominal.mass))
    for _ in range(50):
        on = perturbed_scenario(scenario, dataclasses.replace(scaled, enabled=True), run_rng).object
        assert abs(on.friction / off.friction - 1.0) <= TRUNCATION * scaled.friction_sigma + 1e-9
        assert abs(on.mass / off.mass - 1.0) <= TRUNCATION * scaled.mass_sigma + 1e-9


def test_draws_stay_within_their_bounds_and_only_touch_friction_and_mass():
    nominal = make_scenario()
    rng, _ = generators(ON)
    for _ in range(200):
        scenario = perturbed_scenario(nominal, ON, rng)
        for drawn, base, sigma in ((scenario.object.friction, nominal.object.friction,
                                    ON.friction_sigma),
                                   (scenario.object.mass, nominal.object.mass, ON.mass_sigma)):
            assert abs(drawn / base - 1.0) <= TRUNCATION * sigma
        assert scenario.object.size == nominal.object.size
        assert scenario.object.start == nominal.object.start
        assert scenario.table == nominal.table


def test_large_sigma_keeps_friction_and_mass_positive():
    wild = DisturbanceSettings(enabled=True, seed=3, friction_sigma=2.0, mass_sigma=2.0)
    nominal = make_scenario().object
    for friction, mass in draws(wild, runs=200):
        assert friction >= MIN_SCALE * nominal.friction
        assert mass >= MIN_SCALE * nominal.mass


def test_pose_noise_is_seeded_and_bounded():
    poses = [noisy_pose(PlanarPose(0.5, 0.0, math.pi - 0.001), ON, generators(ON)[1])
             for _ in range(2)]
    assert poses[0] == poses[1]
    assert -math.pi <= poses[0].yaw < math.pi
    _, rng = generators(ON)
    for _ in range(200):
        pose = noisy_pose(START, ON, rng)
        assert pose != START
        assert abs(pose.x - START.x) <= TRUNCATION * ON.pose_noise_m
        assert abs(pose.y - START.y) <= TRUNCATION * ON.pose_noise_m
        assert pose.yaw_error_to(START) <= TRUNCATION * ON.pose_noise_rad


def test_negative_noise_is_rejected():
    with pytest.raises(ValueError, match='pose_noise_m'):
        DisturbanceSettings(pose_noise_m=-0.001)


def test_the_friction_field_stays_within_its_amplitude_and_is_flat_when_disabled():
    scenario = make_scenario()
    settings = dataclasses.replace(ON, friction_field=0.1)
    _, field = draw_run(scenario, settings, generators(settings)[0])
    factors = [field.factor(x, y) for x in (0.2, 0.4, 0.6, 0.8, 1.0) for y in (-0.3, 0.0, 0.3)]
    assert all(0.9 - 1e-12 <= f <= 1.1 + 1e-12 for f in factors)
    assert max(factors) - min(factors) > 0.05  # it varies over the table
    _, flat = draw_run(scenario, DisturbanceSettings(friction_field=0.1), generators(ON)[0])
    assert flat.factor(0.4, 0.1) == 1.0


def test_run_frictions_are_the_draws_of_successive_runs():
    scenario = make_scenario()
    rng, _ = generators(ON)
    drawn = [draw_run(scenario, ON, rng)[0].object.friction for _ in range(4)]
    assert run_frictions(scenario, ON, 4) == drawn
    assert len(set(drawn)) == 4
