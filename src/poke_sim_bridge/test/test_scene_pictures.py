"""Scene pictures: the drawing runs on every kind of geometry and writes a PNG."""
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from poke_interfaces_py.scenario_loader import load_scenario
from poke_sim_bridge.scene_pictures import ReachMask, draw_scenario, main, scene_figure

pytestmark = pytest.mark.unit

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def annulus_masks(scenario, inner: float = 0.3, outer: float = 0.8) -> list[ReachMask]:
    """Stand-in for PyBullet reachability: a ring around each robot's base."""
    xs = np.linspace(scenario.table.x_min, scenario.table.x_max, 40)
    ys = np.linspace(scenario.table.y_min, scenario.table.y_max, 30)
    gx, gy = np.meshgrid(xs, ys)
    masks = []
    for robot in scenario.robots:
        r = np.hypot(gx - robot.base[0], gy - robot.base[1])
        masks.append(ReachMask(xs, ys, (r >= inner) & (r <= outer)))
    return masks


@pytest.mark.parametrize('name', ['s3', 's5'])
def test_draw_scenario_with_fake_reach_writes_png(tmp_path: Path, name: str) -> None:
    scenario = load_scenario(name)
    fig = scene_figure(scenario, annulus_masks(scenario))
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert 'robot1 reachable region' in labels and 'robot2 reachable region' in labels
    path = tmp_path / f'{name}.png'
    fig.savefig(path)
    assert path.read_bytes().startswith(PNG_MAGIC)


def test_draw_scenario_on_a_caller_axes_without_reach() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    draw_scenario(ax, load_scenario('s1'))
    assert ax.get_aspect() == 1.0
    assert 'object start (0.09 x 0.14 x 0.05 m)' in ax.get_legend_handles_labels()[1]


def test_cli_writes_one_png_per_scenario(tmp_path: Path) -> None:
    assert main(['--out', str(tmp_path), '--scenarios', 's1,s6', '--no-reach']) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ['s1.png', 's6.png']
