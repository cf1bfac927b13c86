"""The executor's estimate of the object (poke_planner.execution.object_estimate), against
pokes simulated on an object that is not the nominal one."""
import pytest

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.execution.object_estimate import ObjectEstimator
from poke_sim_bridge.propagator import SimPropagator

pytestmark = pytest.mark.unit

S1 = load_scenario('s1')
NOMINAL = S1.object


@pytest.fixture(scope='module')
def model():
    with SimPropagator(S1) as propagator:
        yield propagator


def struck(real: SimPropagator, estimator: ObjectEstimator, pokes: int) -> list:
    """Strike the object `pokes` times through its -x face (towards +x) at 0.6 m/s, as the
    arm would, and update `estimator` with every outcome; the estimates after each poke."""
    pose, estimates = NOMINAL.start, []
    for _ in range(pokes):
        action = face_poke(pose, NOMINAL.size, 2, 0.6, 0.03, NOMINAL.half_height)
        outcome = real.propagate(pose, action)
        assert outcome.ok, outcome
        estimates.append(estimator.update(pose, action, outcome.final_pose))
        pose = outcome.final_pose
    return estimates


def test_the_estimate_of_a_slipperier_object_gets_within_5_percent_in_two_pokes(model):
    true_friction = 0.75 * NOMINAL.friction
    estimator = ObjectEstimator(NOMINAL.friction, NOMINAL.mass, model)
    prior = estimator.estimate()
    with SimPropagator(S1.with_object_dynamics(true_friction, NOMINAL.mass)) as real:
        first, second = struck(real, estimator, 2)
    assert prior.friction == pytest.approx(NOMINAL.friction)
    assert first.friction < prior.friction
    assert abs(second.friction / true_friction - 1.0) <= 0.05, second
    assert second.friction_std < first.friction_std < prior.friction_std
    assert second.pokes == 2


def test_the_nominal_object_stays_nominal_and_reset_forgets(model):
    estimator = ObjectEstimator(NOMINAL.friction, NOMINAL.mass, model)
    with SimPropagator(S1) as real:
        (estimate,) = struck(real, estimator, 1)
    assert abs(estimate.friction / NOMINAL.friction - 1.0) <= 0.05, estimate
    assert estimator.reset() == ObjectEstimator(NOMINAL.friction, NOMINAL.mass,
                                                model).estimate()


def test_a_poke_the_model_cannot_make_teaches_nothing(model):
    estimator = ObjectEstimator(NOMINAL.friction, NOMINAL.mass, model)
    prior = estimator.estimate()
    far = PlanarPose(1.3, 0.4, 0.0)  # beyond robot 1's reach
    action = face_poke(far, NOMINAL.size, 2, 0.6, 0.03, NOMINAL.half_height)
    assert estimator.update(far, action, far) == prior


def test_the_planner_gets_the_estimate_on_a_lattice_of_the_nominal_object(model):
    estimator = ObjectEstimator(NOMINAL.friction, NOMINAL.mass, model)
    with SimPropagator(S1.with_object_dynamics(0.82 * NOMINAL.friction, NOMINAL.mass)) as real:
        struck(real, estimator, 2)
    step = 0.025
    model = estimator.planning_model(step)
    friction, mass = model['object_friction'], model['object_mass']
    assert model['object_friction_std'] == estimator.estimate().friction_std
    cells = friction / (NOMINAL.friction * step)
    assert cells == pytest.approx(round(cells))
    assert abs(friction - estimator.estimate().friction) <= NOMINAL.friction * step / 2 + 1e-12
    assert abs(mass - estimator.estimate().mass) <= NOMINAL.mass * step / 2 + 1e-12


def test_a_slipperier_object_stopped_by_an_obstacle_pulls_the_estimate_down():
    # S3: a 0.6 m/s poke towards the obstacle on the start-goal line. The nominal object
    # stops 1.4 cm short of it; any object below 0.8 x nominal friction reaches it and rests
    # against it. Candidates under which the object touches the obstacle explain that pose
    # (the poke replayed through the contact), so the estimate moves below them.
    s3 = load_scenario('s3')
    nominal = s3.object
    start = PlanarPose(0.40, 0.02, 0.0)
    action = face_poke(start, nominal.size, 2, 0.6, 0.03, nominal.half_height)
    true_friction = 0.75 * nominal.friction
    with SimPropagator(s3) as model, \
            SimPropagator(s3.with_object_dynamics(true_friction, nominal.mass)) as real:
        executed = real.replay(start, action)
        assert executed.object_collision, executed
        estimate = ObjectEstimator(nominal.friction, nominal.mass, model).update(
            start, action, executed.final_pose)
    assert estimate.pokes == 1
    assert estimate.friction < 0.85 * nominal.friction, estimate


def test_one_poke_the_simulator_cannot_reproduce_does_not_rule_out_the_true_friction(model):
    # The first poke is seen 8 cm beyond where any candidate puts it (a slippery patch, a
    # tracker glitch); two ordinary pokes of the nominal object follow. Without the floor the
    # outlier holds the estimate 22 % off after them; with it, 13 %, and still closing.
    estimator = ObjectEstimator(NOMINAL.friction, NOMINAL.mass, model)
    pose = NOMINAL.start
    action = face_poke(pose, NOMINAL.size, 2, 0.6, 0.03, NOMINAL.half_height)
    rest = model.propagate(pose, action).final_pose
    estimator.update(pose, action, PlanarPose(rest.x + 0.08, rest.y, rest.yaw))
    with SimPropagator(S1) as real:
        *_, before, estimate = struck(real, estimator, 2)
    assert abs(estimate.friction / NOMINAL.friction - 1.0) <= 0.15, estimate
    assert abs(estimate.friction - NOMINAL.friction) < abs(before.friction - NOMINAL.friction)
