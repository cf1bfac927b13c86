"""The planner benchmark's sweep: it survives a trial that raises and resumes from its CSV;
the random-scenario generator is seeded and writes scenarios the loader accepts; the rollout
benchmark prints its table; the stack benchmark writes each trial as it ends, resumes from
its CSV and stops on SIGINT even when started in the background."""
import csv
import signal
import subprocess
import sys

import pytest

from poke_interfaces_py.scenario_loader import load_scenario
from poke_planner.tools import (
    planner_benchmark, random_scenarios, rollout_benchmark, stack_benchmark,
)
from poke_planner.tools.stack_session import GoalOutcome
from poke_planner.tools.trial_csv import TrialWriter

pytestmark = pytest.mark.unit


def test_generated_scenarios_are_seeded_valid_and_of_every_kind(tmp_path):
    first = random_scenarios.write_scenarios(30, 5, tmp_path / 'a')
    again = random_scenarios.write_scenarios(30, 5, tmp_path / 'b')
    assert [p.read_text() for p in first] == [p.read_text() for p in again]
    other = random_scenarios.write_scenarios(3, 6, tmp_path / 'c')
    assert other[0].read_text() != first[0].read_text()
    scenarios = [load_scenario(str(p)) for p in first]
    assert [s.name for s in scenarios[:2]] == ['random5-000', 'random5-001']
    assert any(s.divider is not None for s in scenarios)
    assert any(s.obstacles for s in scenarios)
    assert any(s.robots[1].base[0] > 1.6 for s in scenarios)  # a goal beyond robot 1's reach
    assert len({s.object.size for s in scenarios}) == len(scenarios)


def test_random_spec_expands_to_files_and_bad_specs_are_refused(tmp_path):
    names = random_scenarios.expand(['s1', 'random:2:3'], tmp_path)
    assert names[0] == 's1' and [load_scenario(n).name for n in names[1:]] == [
        'random3-000', 'random3-001']
    for bad in ('random:x', 'random:0', 'random:2:-1', 'random:1:2:3'):
        with pytest.raises(ValueError, match='random:COUNT'):
            random_scenarios.expand([bad], tmp_path)


def test_a_trial_that_raises_is_recorded_as_an_error():
    trial = planner_benchmark.run_trial(('pokerrt', 'no/such/scenario.yaml', 0, 5.0, ''))
    assert trial.status == planner_benchmark.ERROR and not trial.verified
    assert 'no/such/scenario.yaml' in trial.reason


def test_a_rerun_resumes_from_the_csv(tmp_path, capsys):
    path = tmp_path / 'planner.csv'
    common = ['--planners', 'pokerrt', '--scenarios', 's1', '--workers', '1', '--budget', '30',
              '--csv', str(path)]
    assert planner_benchmark.main(['--trials', '1', *common]) == 0
    assert planner_benchmark.main(['--trials', '2', *common]) == 0
    assert '2 trials, 1 already in' in capsys.readouterr().err
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    assert [(r['scenario'], r['seed'], r['status']) for r in rows] == [
        ('s1', '0', 'SUCCESS'), ('s1', '1', 'SUCCESS')]
    assert planner_benchmark.main(['--trials', '2', *common]) == 0
    assert '2 trials, 2 already in' in capsys.readouterr().err


def test_setting_overrides_follow_the_parameter_rule():
    def settings(text):
        return planner_benchmark.planner_settings(30, planner_benchmark.parse_settings(text))

    overridden = settings('dataset_size=150;goal_bias=1')
    assert (overridden.time_budget_s, overridden.dataset_size, overridden.goal_bias) == \
        (30.0, 150, 1.0)
    with pytest.raises(ValueError, match='unknown planner settings: speed'):
        settings('speed=2')
    with pytest.raises(ValueError, match="parameter 'dataset_size' must be an integer"):
        settings('dataset_size=1.5')


def test_models_are_built_before_the_first_trial_and_timed_apart(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv('POKERRT_CACHE_DIR', str(tmp_path / 'cache'))
    path = tmp_path / 'planner.csv'
    assert planner_benchmark.main([
        '--planners', 'informed_pokerrt', '--scenarios', 's1', '--trials', '2', '--workers', '1',
        '--budget', '30', '--setting', 'dataset_size=20', '--setting', 'fastest_pokes=5',
        '--setting', 'rollout_workers=2', '--csv', str(path)]) == 0
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    # The cold cache's data set is simulated once, before seed 0, on the planner's two
    # rollout workers (trials run in this process, so the planner may start them).
    assert [float(r['models_s']) > 0.0 for r in rows] == [True, False]
    assert all(r['status'] == 'SUCCESS' for r in rows)
    assert '| median models s |' in capsys.readouterr().out


def test_a_csv_with_other_columns_is_refused_not_mixed(tmp_path, capsys):
    path = tmp_path / 'planner.csv'
    path.write_text('planner,scenario,seed\npokerrt,s1,0\n')
    with pytest.raises(SystemExit):
        planner_benchmark.main(['--planners', 'pokerrt', '--scenarios', 's1', '--csv', str(path)])
    assert 'start over with --fresh' in capsys.readouterr().err


def test_rollout_benchmark_prints_one_row_per_planner_and_scenario(capsys):
    assert rollout_benchmark.main(['--planners', 'pokerrt', '--scenarios', 's1', '--seeds', '1',
                                   '--budget', '30']) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith('| planner | scenario |') and len(lines) == 3
    cells = [cell.strip() for cell in lines[2].strip('|').split('|')]
    assert cells[:2] == ['pokerrt', 's1'] and float(cells[4]) > 0.0
    assert cells[5] == '1/1'  # PokeRRT is not cut short by time: the same plan on 2 workers


def test_the_stack_benchmark_counts_failures_by_cause_and_estimate_errors_by_poke():
    trials = [
        stack_benchmark.Trial('robust', 's1', 0, GoalOutcome(
            'SUCCEEDED', '', 4, 1, task_time_s=10.0, initial_planning_s=1.0,
            friction_after=(0.28, 0.29, 0.30), strike_frictions=(0.28, 0.30, 0.32)),
            friction=0.30),
        stack_benchmark.Trial('robust', 's1', 1, GoalOutcome(
            'FAILED', 'beyond reach', 1, failure='OUT_OF_REACH', initial_planning_s=3.0,
            friction_after=(0.33,)), friction=0.30),
        stack_benchmark.Trial('nominal', 's1', 0, GoalOutcome('FAILED', 'no plan',
                                                              failure='NO_PLAN')),
    ]
    table = stack_benchmark.summary_table(trials, ['robust', 'nominal'], ['s1'], set())
    robust, nominal = table.splitlines()[2:]
    assert robust.startswith('| robust, s1 | 0.50 (1/2) | 10.00 |')
    assert '| 2.00 | OUT_OF_REACH 1 |' in robust  # median first plan, then the causes
    assert nominal.startswith('| nominal, s1 | 0.00 (0/1) | - |') and 'NO_PLAN 1' in nominal
    errors = stack_benchmark.estimation_table(trials[:2]).splitlines()[2:]
    assert errors[0].startswith('| 1 | 2 | 0.083 |')  # |0.28/0.3 - 1| and |0.33/0.3 - 1|
    assert errors[1].startswith('| 2 | 1 | 0.033 |') and len(errors) == 3
    # Against the friction met: 0.28 after poke 1 (exact), mean(0.28, 0.30) after poke 2; the
    # second trial reported no strike frictions.
    assert errors[0].endswith('| 0.000 | 0.000 |')
    assert errors[1].endswith('| 0.000 | 0.000 |')


def test_the_stack_benchmark_csv_holds_each_trial_as_soon_as_it_ends(tmp_path):
    path = tmp_path / 'stack.csv'
    table = TrialWriter(path, stack_benchmark.StackRow)
    trial = stack_benchmark.Trial('robust', 's1', 0, GoalOutcome(
        'SUCCEEDED', '', 4, 1, 2.5, 1.25, 3.75, 0.01, 0.02, 4.0, '', 1.5,
        friction_after=(0.28, 0.29), strike_frictions=(0.3,)), friction=0.3)
    table.write(stack_benchmark.to_row(trial, stack_benchmark.Sweep('full', 0, 0.0)))
    # Still open, as during a sweep that is then killed: the row is already on disk.
    rows = list(csv.DictReader(path.open()))
    table.close()
    assert [(r['configuration'], r['scenario'], r['pokes_executed'], r['succeeded'])
            for r in rows] == [('robust', 's1', '4', 'True')]
    # A rerun reads it back as it was, per-poke values and all.
    assert stack_benchmark.finished_trials(path, stack_benchmark.Sweep('full', 0, 0.0)) == {
        ('robust', 's1', 0): trial}


def test_a_stack_benchmark_rerun_skips_the_trials_done_and_retries_those_the_stack_failed(
        tmp_path):
    path = tmp_path / 'stack.csv'
    sweep = stack_benchmark.Sweep('full', 3, 0.0)
    outcomes = {0: GoalOutcome('FAILED', 'no plan', failure='NO_PLAN'),
                1: GoalOutcome(stack_benchmark.STACK_ERROR, 'the sim bridge died')}
    with TrialWriter(path, stack_benchmark.StackRow) as table:
        for k, outcome in outcomes.items():
            table.write(stack_benchmark.to_row(
                stack_benchmark.Trial('nominal', 's2', k, outcome), sweep))
    assert list(stack_benchmark.finished_trials(path, sweep)) == [('nominal', 's2', 0)]
    for other in (stack_benchmark.Sweep('basic', 3, 0.0), stack_benchmark.Sweep('full', 3, 1.0)):
        with pytest.raises(ValueError, match='disturbance full, seed 3, real_time_factor 0: '
                                             'start over with --fresh'):
            stack_benchmark.finished_trials(path, other)
    assert stack_benchmark.finished_trials(tmp_path / 'none.csv', sweep) == {}
    # Every trial of a cell done before: no stack is started for it.
    assert stack_benchmark.run_scenario(load_scenario('s2'), 'nominal', 2, None, 1.0, tmp_path,
                                        print, skip={0, 1}) == []


def test_sigint_interrupts_a_tool_started_with_sigint_ignored():
    # A shell starts a background job (`make bench-stack &`) with SIGINT ignored.
    program = ('import sys, time\n'
               'from poke_planner.tools.stack_session import interrupt_on_sigterm\n'
               'interrupt_on_sigterm()\n'
               'try:\n'
               '    print("ready", flush=True)\n'
               '    time.sleep(60)\n'
               'except KeyboardInterrupt:\n'
               '    print("interrupted", flush=True)\n')
    process = subprocess.Popen(
        [sys.executable, '-c', program], stdout=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert process.stdout.readline().strip() == 'ready'
    process.send_signal(signal.SIGINT)
    out, _ = process.communicate(timeout=20)
    assert out.strip() == 'interrupted' and process.returncode == 0
