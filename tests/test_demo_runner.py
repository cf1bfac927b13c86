"""The demo end to end: `python -m poke_planner.tools.demo` on s1 with the sim at full speed.

It runs the installed stack (recorder, sim bridge, planner, executor) in its own process,
exactly as `make demo` does, and checks the run directory and the printed result.
"""
import subprocess
import sys

import pytest

pytestmark = pytest.mark.stack

DEMO_TIMEOUT_S = 240.0
"""Bound on the whole demo; s1 plans in about a second and strikes run unpaced."""


def test_demo_runner_succeeds_on_s1_and_leaves_a_bag_and_a_report(tmp_path):
    runs_dir = tmp_path / 'runs'
    done = subprocess.run(
        [sys.executable, '-m', 'poke_planner.tools.demo', '--scenario', 's1',
         '--runs-dir', str(runs_dir), '--real-time-factor', '0', '--timeout', '180'],
        capture_output=True, text=True, timeout=DEMO_TIMEOUT_S)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    (run_dir,) = runs_dir.iterdir()
    assert run_dir.name.endswith('-s1')
    assert (run_dir / 'bag' / 'metadata.yaml').is_file(), output
    assert (run_dir / 'report.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'SUCCEEDED' in done.stdout
    assert 'success: yes' in done.stdout
    assert 'Traceback' not in output
