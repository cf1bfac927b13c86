"""The table benchmark: a closed-loop trial succeeds in S1 (PokeRRT, and the push baseline)
and fails with the cause when the object leaves the table; a trial's row follows from its
seeds; a trial that raises is an ERROR row; a rerun resumes from a partial CSV without
running the trials it holds; the tables set the paper's numbers beside ours; the low-impulse
planners never plan a strike above 0.2 m/s; the pick-and-place baseline runs open loop (one
action, never replanned) and fails S4 and S6 as the paper's does; nothing of it imports
rclpy."""
import csv
import dataclasses
import math
import subprocess
import sys

import pytest

from poke_interfaces_py.domain import PickPlaceAction, PlanarPose, PlanResult, PokePlan
from poke_interfaces_py.geometry import face_poke
from poke_interfaces_py.outcome import Infeasibility, InfeasibleKind, PokeOutcome
from poke_interfaces_py.scenario import GoalRegion
from poke_interfaces_py.scenario_loader import load_scenario
from poke_interfaces_py.settings import SettingError
from poke_planner.planning import make_planner
from poke_planner.planning.low_impulse import LOW_IMPULSE_SPEED_MAX
from poke_planner.planning.problem import PlanningProblem, PlanningResult
from poke_planner.planning.settings import PlannerSettings
from poke_planner.tools import table_benchmark, table_report
from poke_planner.tools.closed_loop import TrialFailure, run_goal
from poke_planner.tools.table_trial import (
    ESTIMATED_POKES, WALL_CLOCK_COLUMNS, TableTrial, TrialSpec, run_trial,
)
from poke_planner.tools.trial_csv import TrialWriter
from poke_sim_bridge.disturbance import disturbance_settings
from poke_sim_bridge.propagator import SimPropagator
from poke_sim_bridge.simulated_run import ExecutedStrike, SimulatedRun

pytestmark = pytest.mark.unit

NAN = float('nan')

BUDGET_S = 30.0


@pytest.fixture(scope='module')
def s1_twice():
    """Trial 0 of S1 with PokeRRT as the stack is configured, run twice on this worker (the
    second time with the planner it built for the first)."""
    spec = TrialSpec('pokerrt', load_scenario('s1'), 0, 7, 'full', '',
                     table_benchmark.loop_config(BUDGET_S, ''))
    return run_trial(spec), run_trial(spec)


def test_a_closed_loop_trial_of_s1_with_pokerrt_succeeds(s1_twice):
    trial = s1_twice[0]
    assert trial.succeeded and trial.failure == '', trial.reason
    assert trial.goal_distance_m <= 0.05 and trial.pokes >= 1 and trial.plans == trial.replans + 1
    # Task time: planning wall time, the estimator's updates and the strikes' simulated time
    # (about 2 s each: the arm's transfer, approach, strike and lift, and the slide).
    assert trial.task_time_s == pytest.approx(
        trial.planning_s + trial.estimation_s + trial.execution_s)
    assert 1.0 * trial.pokes < trial.execution_s < 4.0 * trial.pokes
    assert trial.friction != pytest.approx(0.3) and trial.friction_estimate > 0.0
    assert 0.0 < trial.initial_planning_s <= trial.planning_s


def test_a_trial_keeps_the_estimate_after_each_of_its_first_pokes(s1_twice):
    trial = s1_twice[0]
    assert trial.pokes >= ESTIMATED_POKES  # S1's 0.43 m take four pokes or more
    for k in range(1, ESTIMATED_POKES + 1):
        estimate, met = trial.friction_after(k)
        # The pokes met the run's friction times the full model's field, within +-10 %.
        assert met == pytest.approx(trial.friction, rel=0.1) and met != trial.friction
        assert estimate == pytest.approx(met, rel=0.15)
    assert len({trial.friction_after(k)[0] for k in range(1, ESTIMATED_POKES + 1)}) > 1


def test_a_closed_loop_trial_of_s1_with_the_push_baseline_succeeds():
    # A push rollout costs about 15 poke rollouts: its plans take 10-25 s on a loaded 2-core
    # machine, so it gets more than the other trials' budget.
    spec = TrialSpec('push', load_scenario('s1'), 0, 7, 'full', '',
                     table_benchmark.loop_config(4 * BUDGET_S, ''))
    trial = run_trial(spec)
    assert trial.succeeded and trial.failure == '', trial.reason
    assert trial.goal_distance_m <= 0.05 and trial.pokes >= 4  # 0.43 m, 14.5 cm a push at most
    assert trial.task_time_s == pytest.approx(
        trial.planning_s + trial.estimation_s + trial.execution_s)
    # Each push executed at 5 cm/s: the approach's 3 cm and at least 2 cm of push, besides
    # the arm's transfer, descent and retreat.
    assert trial.execution_s > trial.pokes * (1.0 + 0.05 / 0.05)


def test_a_trial_gives_the_same_row_from_the_same_seeds(s1_twice):
    first, again = (dataclasses.asdict(t) for t in s1_twice)
    assert first['models_s'] > 0.0 and again['models_s'] == 0.0  # built once, then reused
    for column in WALL_CLOCK_COLUMNS:
        first.pop(column), again.pop(column)
    assert first == again


def test_a_trial_that_raises_is_an_error_row_and_the_sweep_goes_on():
    spec = TrialSpec('no_such_planner', load_scenario('s1'), 0, 0, 'basic', '',
                     table_benchmark.loop_config(BUDGET_S, ''))
    trial = run_trial(spec)
    assert not trial.succeeded and trial.failure_cause is TrialFailure.ERROR
    assert 'no_such_planner' in trial.reason


class OnePokePlanner:
    """Plans one given poke from wherever the object is."""

    def __init__(self, scenario, action):
        self.scenario, self.action, self.settings = scenario, action, PlannerSettings()

    def solve(self, problem, termination, seed):
        landing = PlanarPose(problem.start.x, problem.start.y - 0.05, problem.start.yaw)
        return PlanningResult(PlanResult.SUCCESS, 'one poke',
                              PokePlan((self.action,), (problem.start, landing)))


def test_a_trial_whose_strike_sends_the_object_off_the_table_fails_for_that():
    s1 = load_scenario('s1')
    start = PlanarPose(0.40, -0.38, 0.0)  # 5 cm from the table's edge at y = -0.5
    scenario = dataclasses.replace(s1, object=dataclasses.replace(s1.object, start=start))
    towards_edge = face_poke(start, scenario.object.size, 1, 1.0, 0.03,
                             scenario.object.half_height)
    config = dataclasses.replace(table_benchmark.loop_config(BUDGET_S, ''), estimation=None)
    with SimulatedRun(scenario, disturbance_settings('basic', 3)) as run:
        outcome = run_goal(OnePokePlanner(scenario, towards_edge), run,
                           GoalRegion((0.40, -0.20), 0.05), config, None, 0)
    assert not outcome.succeeded and outcome.failure is TrialFailure.OFF_TABLE
    assert 'left the table' in outcome.reason and outcome.pokes == 0 and outcome.execution_s > 0


class DriftThenNoPlanPlanner(OnePokePlanner):
    """Plans two pokes of 10 cm along -y, then finds no plan from anywhere."""

    def __init__(self, scenario, action):
        super().__init__(scenario, action)
        self.requests = 0

    def solve(self, problem, termination, seed):
        self.requests += 1
        if self.requests > 1:
            return PlanningResult(PlanResult.NO_PLAN, 'no plan from here')
        start = problem.start
        poses = tuple(PlanarPose(start.x, start.y - 0.1 * k, start.yaw) for k in range(3))
        return PlanningResult(PlanResult.SUCCESS, 'two pokes',
                              PokePlan((self.action, self.action), poses))


class DriftThenRefuseRun:
    """A run whose first strike lands 10 cm off its plan and whose second the arm refuses."""

    def __init__(self, start):
        self.pose, self.strikes = start, 0

    def observe(self):
        return self.pose

    def strike(self, action):
        self.strikes += 1
        if self.strikes > 1:
            refusal = Infeasibility(InfeasibleKind.CONTACT_POINT_COLLISION, 'arm collides')
            return ExecutedStrike(PokeOutcome.infeasible(refusal), None, 0.3)
        self.pose = PlanarPose(self.pose.x + 0.1, self.pose.y - 0.1, self.pose.yaw)
        return ExecutedStrike(PokeOutcome(self.pose, sim_time=2.0), self.pose, 0.3)


def test_a_resumed_poke_the_arm_refuses_where_nothing_plans_fails_the_trial_for_no_plan():
    scenario = load_scenario('s1')
    start = scenario.object.start
    poke = face_poke(start, scenario.object.size, 1, 0.5, 0.03, scenario.object.half_height)
    config = dataclasses.replace(table_benchmark.loop_config(BUDGET_S, ''), estimation=None)
    outcome = run_goal(DriftThenNoPlanPlanner(scenario, poke), DriftThenRefuseRun(start),
                       GoalRegion((start.x, start.y - 0.2), 0.05), config, None, 0)
    assert not outcome.succeeded and outcome.failure is TrialFailure.NO_PLAN
    assert 'refused poke 2' in outcome.reason and 'no plan from here' in outcome.reason
    assert (outcome.pokes, outcome.plans, outcome.replans) == (1, 2, 1)


def pick_and_place_trial(scenario: str) -> TableTrial:
    return run_trial(TrialSpec('pick_and_place', load_scenario(scenario), 0, 7, 'full', '',
                               table_benchmark.loop_config(BUDGET_S, '')))


def test_a_closed_loop_trial_of_s1_with_pick_and_place_succeeds_in_one_open_loop_action():
    trial = pick_and_place_trial('s1')
    assert trial.succeeded and trial.failure == '', trial.reason
    assert (trial.pokes, trial.plans, trial.replans) == (1, 1, 0)
    assert trial.goal_distance_m <= 0.05 and trial.estimation_s == 0.0  # nothing to learn from
    # Task time: the plan's wall time and the pick-and-place's simulated seconds (the arm's
    # transfer, descent, grasp, lift, carry, place and return).
    assert trial.task_time_s == pytest.approx(trial.planning_s + trial.execution_s)
    assert 3.0 < trial.execution_s < 10.0


@pytest.mark.parametrize('scenario, why', [('s4', 'too wide'), ('s6', 'out of robot 1')])
def test_pick_and_place_trials_of_s4_and_s6_fail_without_a_plan(scenario, why):
    trial = pick_and_place_trial(scenario)
    assert not trial.succeeded and trial.failure_cause is TrialFailure.NO_PLAN
    assert why in trial.reason and trial.pokes == 0 and trial.execution_s == 0.0


class OnePickPlacePlanner(OnePokePlanner):
    """Plans one given pick-and-place from wherever the object is, predicting the goal."""

    def solve(self, problem, termination, seed):
        return PlanningResult(PlanResult.SUCCESS, 'one pick-and-place',
                              PokePlan((self.action,), (problem.start, self.action.place_pose)))


def test_a_pick_and_place_that_misses_the_goal_fails_without_replanning():
    scenario = load_scenario('s1')
    start = scenario.object.start
    short = PickPlaceAction(start, start.yaw + math.pi / 2.0, PlanarPose(0.60, 0.10, 0.0), 0.1)
    config = dataclasses.replace(table_benchmark.loop_config(BUDGET_S, ''), estimation=None)
    with SimulatedRun(scenario, disturbance_settings('basic', 3)) as run:
        outcome = run_goal(OnePickPlacePlanner(scenario, short), run, scenario.goal, config,
                           None, 0)
        assert run.observe().distance_to(short.place_pose) < 0.01  # it was carried there
    assert not outcome.succeeded and outcome.failure is TrialFailure.MISSED_GOAL
    assert (outcome.pokes, outcome.plans, outcome.replans) == (1, 1, 0)
    assert 'open loop' in outcome.reason


def test_the_table_benchmark_takes_pick_and_place_and_sets_the_papers_row_beside(tmp_path,
                                                                                 capsys):
    assert table_benchmark.main(['--trials', '0', '--scenarios', 's1,s4',
                                 '--planners', 'pick_and_place', '--csv',
                                 str(tmp_path / 'table.csv'), '--figures', '']) == 0
    assert '| pick_and_place | paper | 16.29 (3.76) | N/A | 0.67 (0.00) (S1-S6) |' in \
        capsys.readouterr().out


def test_a_rerun_runs_only_the_trials_missing_from_the_csv(tmp_path, capsys):
    # A planning budget of 0.05 s: each trial fails at once, so the test is about the sweep.
    path, budget = tmp_path / 'table.csv', 0.05
    done = TableTrial('pokerrt', 's1', 0, 0, 'basic', '', budget, False, 'NO_PLAN_IN_TIME',
                      'written by an earlier run', 0, 0, 1, 1.0, 1.0, 0.0, 0.0, 0.3, 0.3, 0.09,
                      *[NAN] * 8, 0.0)
    with TrialWriter(path, TableTrial) as writer:
        writer.write(done)
    assert table_benchmark.main([
        '--trials', '2', '--scenarios', 's1', '--planners', 'pokerrt', '--workers', '1',
        '--disturbance', 'basic', '--budget', str(budget), '--csv', str(path),
        '--figures', str(tmp_path / 'figures')]) == 0
    assert '2 trials, 1 already in' in capsys.readouterr().err
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    assert [(r['trial'], r['reason']) for r in rows[:1]] == [('0', 'written by an earlier run')]
    assert [(r['trial'], r['failure']) for r in rows[1:]] == [('1', 'NO_PLAN_IN_TIME')]
    assert sorted(p.name for p in (tmp_path / 'figures').iterdir()) == [
        'table_pokes.png', 'table_success.png', 'table_task_time.png']


def test_generated_scenarios_run_random_trials_each_pooled_in_one_column(tmp_path, capsys):
    path, budget = tmp_path / 'table.csv', 0.05
    assert table_benchmark.main([
        '--trials', '2', '--random-trials', '1', '--scenarios', 's1,random:2:5',
        '--planners', 'pokerrt', '--workers', '1', '--disturbance', 'basic',
        '--budget', str(budget), '--csv', str(path), '--figures', '']) == 0
    out = capsys.readouterr()
    assert '4 trials, 0 already in' in out.err  # 2 in S1, 1 in each generated scenario
    assert sorted(p.name for p in (tmp_path / 'scenarios').iterdir()) == [
        'random5-000.yaml', 'random5-001.yaml']
    with path.open() as handle:
        assert sorted(r['scenario'] for r in csv.DictReader(handle)) == [
            'random5-000', 'random5-001', 's1', 's1']
    assert '| pokerrt | 0.00 (0/2) | 0.00 (0/2) |' in out.out  # S1, generated (2)
    assert '1 per generated scenario' in out.out and '| S1 | generated (2) |' in out.out


def test_a_sweep_runs_trial_index_by_trial_index_so_a_part_of_it_fills_every_cell():
    s1, s3 = load_scenario('s1'), load_scenario('s3')
    order = table_benchmark.sweep_order(['pokerrt', 'push'], [s1, s3], {'s1': 2, 's3': 1})
    assert [(planner, scenario.name, trial) for planner, scenario, trial in order] == [
        ('pokerrt', 's1', 0), ('push', 's1', 0), ('pokerrt', 's3', 0), ('push', 's3', 0),
        ('pokerrt', 's1', 1), ('push', 's1', 1)]


def test_settings_override_the_executors_values_as_well_as_the_planners():
    stack = table_benchmark.loop_config(BUDGET_S, '')
    nominal = table_benchmark.loop_config(
        BUDGET_S, 'estimate_object=false;last_poke_margin_m=0;robust_samples=0;max_replans=3')
    assert stack.estimation is not None and stack.policy.last_poke_margin_m > 0.0
    assert stack.planner.robust_samples > 0
    assert nominal.estimation is None and nominal.policy.last_poke_margin_m == 0.0
    assert nominal.planner.robust_samples == 0 and nominal.policy.max_replans == 3
    assert nominal.policy.replan_position_m == stack.policy.replan_position_m
    with pytest.raises(SettingError, match='estimate_object'):
        table_benchmark.loop_config(BUDGET_S, 'estimate_object=0.5')
    with pytest.raises(SettingError, match='unknown planner settings: estimate'):
        table_benchmark.loop_config(BUDGET_S, 'estimate=false')


def _trial(planner, scenario, trial, succeeded, task_time_s, pokes, first_plan_s=NAN,
           after=(NAN,) * 3, met=(NAN,) * 3):
    return TableTrial(planner, scenario, trial, 0, 'full', '', 240.0, succeeded,
                      '' if succeeded else 'OFF_TABLE', '', pokes, 0, 1, task_time_s,
                      task_time_s, 0.0, 0.0, 0.0, 0.3, 0.09, 0.3, first_plan_s, *after, *met,
                      0.0)


def test_table_one_sets_mean_and_stddev_beside_the_papers_and_averages_success():
    trials = [_trial('pokerrt', 's1', 0, True, 10.0, 4), _trial('pokerrt', 's1', 1, True, 14.0, 6),
              _trial('low_impulse_pokerrt', 's5', 0, False, 240.0, 0)]
    cells = table_report.summarize(trials)
    table = table_report.table_one(cells, ['pokerrt', 'low_impulse_pokerrt'], ['s1', 's5'])
    assert '| pokerrt | ours | 12.00 (2.83) | - | 1.00 (0.00) |' in table
    assert '| pokerrt | paper | 49.69 (21.11) | 116.35 (89.72) | 0.88 (0.31) (S1-S6) |' in table
    assert '| low_impulse_pokerrt | ours | - | - | 0.00 (0.00) |' in table
    assert '| low_impulse_pokerrt | paper | 123.71 (36.72) | N/A | 0.63 (0.18) (S1-S6) |' in table
    pokes = table_report.table_two(cells, ['pokerrt'], ['s1'])
    assert '| pokerrt | ours | 5.00 (1.41) |' in pokes and '| pokerrt | paper | 6.10 |' in pokes
    assert table_report.failure_lines(cells, ['low_impulse_pokerrt'], ['s5']) == [
        '- low_impulse_pokerrt, S5: OFF_TABLE 1']


def test_the_report_gives_the_median_first_plan_and_the_estimates_error_after_each_poke():
    trials = [_trial('pokerrt', 's1', 0, True, 10.0, 4, 1.0, (0.36, 0.33, 0.31), (0.3, 0.3, 0.3)),
              _trial('pokerrt', 's1', 1, False, 20.0, 2, 3.0, (0.24, 0.28, NAN),
                     (0.3, 0.25, NAN)),
              _trial('pokerrt', 's1', 2, True, 10.0, 0, 2.5)]
    cells = table_report.summarize(trials)
    assert table_report.initial_planning_table(cells, ['pokerrt'], ['s1', 's2']).splitlines()[-1] \
        == '| pokerrt | 2.50 | - |'
    table = table_report.estimation_table(trials, ['pokerrt']).splitlines()
    # After 1 poke: errors 0.2 and 0.2 (vs the draw and vs the friction met alike); after 2,
    # 0.1 and 0.067 vs the draw, 0.1 and 0.12 vs what the pokes met; after 3, one trial.
    assert table[2] == '| pokerrt | 1 | 2 | 0.200 | 0.200 | 0.200 | 0.200 |'
    assert table[3] == '| pokerrt | 2 | 2 | 0.083 | 0.097 | 0.110 | 0.118 |'
    assert table[4] == '| pokerrt | 3 | 1 | 0.033 | 0.033 | 0.033 | 0.033 |'
    assert table_report.estimation_table(trials[2:], ['pokerrt']) is None  # nothing learnt


def test_the_papers_pattern_is_checked_claim_by_claim_on_the_cells():
    scenarios = table_report.PAPER_SCENARIOS
    trials = [_trial('pokerrt', s, 0, True, 20.0, 5) for s in scenarios]
    trials += [_trial('push', s, 0, s not in ('s5', 's6'), 10.0 if s == 's1' else 60.0, 6)
               for s in scenarios]
    trials += [_trial('pick_and_place', s, 0, True, 6.0, 1) for s in scenarios[:3]]
    checks = {c.claim: c for c in table_report.paper_pattern(table_report.summarize(trials))}
    assert checks['pokerrt succeeds in all six'].verdict == table_report.Verdict.HOLDS
    pushing = checks['push fails in S5 and S6 and succeeds in S1, S2, S3, S4']
    assert pushing.verdict == table_report.Verdict.HOLDS and 'S5 0/1' in pushing.evidence
    # Pushing beats poking in S1 (10 s against 20 s); in S5 and S6 it has no task time.
    below = checks["pokerrt's task time is below push's in every scenario"]
    assert below.verdict == table_report.Verdict.DOES_NOT_HOLD
    assert 'S1 20.0 s against 10.0 s' in below.evidence and 'S6 20.0 s against none' in below.line()
    grasping = checks['pick_and_place fails in S4 and S6 and succeeds in S1, S2, S3, S5']
    assert grasping.verdict == table_report.Verdict.NOT_RUN
    assert grasping.evidence == 'no trials in S4, S5, S6'
    assert 'pokerrt_star succeeds in all six' not in checks  # it did not run
    generated = table_report.summarize([_trial('push', 'random0-003', 0, True, 9.0, 3)])
    assert table_report.paper_pattern(generated) == []  # the paper's claims are about S1-S6


@pytest.mark.parametrize('name', ['low_impulse_pokerrt', 'low_impulse_pokerrt_star'])
def test_the_low_impulse_planners_never_plan_a_strike_above_0_2_m_s(name):
    scenario = load_scenario('s1')
    goal = GoalRegion((scenario.object.start.x + 0.08, scenario.object.start.y), 0.03)
    planner = make_planner(name, scenario, SimPropagator, PlannerSettings(
        time_budget_s=BUDGET_S, dataset_size=40, fastest_pokes=10, speed_max=1.0))
    try:
        planner.settings = PlannerSettings(speed_max=1.0)  # as planner_node sets them
        result = planner.solve(PlanningProblem(scenario, scenario.object.start, goal), seed=1)
    finally:
        planner.close()
    assert result.succeeded, result.reason
    speeds = [action.speed for action in result.plan.actions]
    assert max(speeds) <= LOW_IMPULSE_SPEED_MAX and planner.settings.speed_max == 0.2
    assert result.plan.num_pokes >= 2  # 8 cm take several slow pokes (2-3 cm each)


def test_the_table_benchmark_imports_no_rclpy():
    probe = ('import sys, poke_planner.tools.table_benchmark; '
             "print('rclpy' in sys.modules)")
    done = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                          timeout=120, check=True)
    assert done.stdout.strip().splitlines()[-1] == 'False'
