"""A data set of random pokes from the simulator: the displacement each poke causes.

PokeRRT* (journal version) uses it twice: the rewiring radius r is the mean displacement of
random pokes, and Δq proposals predict where a poke will take the object before the poke is
simulated. Entries are in the object's frame (contour arc length, speed → dx, dy, dyaw), so
they transfer to any resting pose. Generating it costs a few seconds, so it is cached on disk
under $POKERRT_CACHE_DIR (default ~/.cache/pokerrt), keyed by everything that shapes it.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from poke_interfaces_py.domain import PlanarPose
from poke_interfaces_py.scenario import Scenario
from poke_planner.propagator import Propagator
from poke_planner.settings import PlannerSettings
from poke_sim_bridge.contour import contour_point, make_poke, perimeter

FORMAT_VERSION = 1


@dataclass(frozen=True)
class PokeDataset:
    """Rows of (arc length s, speed, dx, dy, dyaw) with displacements in the object frame."""

    rows: np.ndarray

    @property
    def mean_displacement(self) -> float:
        return float(np.mean(np.hypot(self.rows[:, 2], self.rows[:, 3])))

    @property
    def long_displacement(self) -> float:
        """A long poke: the 75th percentile of the displacements."""
        return float(np.percentile(np.hypot(self.rows[:, 2], self.rows[:, 3]), 75))

    @property
    def max_displacement(self) -> float:
        return float(np.max(np.hypot(self.rows[:, 2], self.rows[:, 3])))

    def predict(self, pose: PlanarPose) -> np.ndarray:
        """Predicted resting (x, y, yaw) of every entry applied at `pose`, shape (n, 3)."""
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy, dyaw = self.rows[:, 2], self.rows[:, 3], self.rows[:, 4]
        return np.column_stack([pose.x + c * dx - s * dy, pose.y + s * dx + c * dy, pose.yaw + dyaw])


def dataset_key(scenario: Scenario, settings: PlannerSettings, origin: PlanarPose) -> str:
    """Hash of everything that shapes the data set."""
    payload = {'version': FORMAT_VERSION, 'object': asdict(scenario.object),
               'table_friction': scenario.table.friction, 'robot': scenario.poking_robot.base,
               'origin': asdict(origin), 'size': settings.dataset_size, 'seed': settings.seed,
               'd_extend': settings.d_extend, 'corner_margin': settings.corner_margin,
               'speeds': (settings.speed_min, settings.speed_max)}
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:16]


def cache_dir() -> Path:
    return Path(os.environ.get('POKERRT_CACHE_DIR', Path.home() / '.cache' / 'pokerrt'))


def load_or_generate(scenario: Scenario, settings: PlannerSettings,
                     propagator: Propagator) -> PokeDataset:
    """The cached data set for this scenario and settings, generating it if absent."""
    origin = scenario.object.start
    path = cache_dir() / f'pokes-{scenario.name}-{dataset_key(scenario, settings, origin)}.npy'
    if path.exists():
        return PokeDataset(np.load(path))
    dataset = generate(scenario, settings, propagator, origin)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(f'.{os.getpid()}.tmp.npy')
    np.save(temporary, dataset.rows)
    os.replace(temporary, path)  # atomic: concurrent workers never read half a file
    return dataset


def generate(scenario: Scenario, settings: PlannerSettings, propagator: Propagator,
             origin: PlanarPose) -> PokeDataset:
    """Simulate `dataset_size` attempts of random contour points and speeds from `origin`."""
    rng = np.random.default_rng(settings.seed)
    size, height = scenario.object.size, scenario.object.half_height
    rows = []
    for _ in range(settings.dataset_size):
        s = float(rng.uniform(0.0, perimeter(size)))
        point, normal, corner_distance = contour_point(origin, size, s)
        if corner_distance < settings.corner_margin:
            continue
        speed = float(rng.uniform(settings.speed_min, settings.speed_max))
        outcome = propagator.propagate(origin, make_poke(point, normal, speed, settings.d_extend,
                                                         height))
        if not outcome.ok:
            continue
        end = outcome.final_pose
        c, si = math.cos(origin.yaw), math.sin(origin.yaw)
        dx, dy = end.x - origin.x, end.y - origin.y
        rows.append((s, speed, c * dx + si * dy, -si * dx + c * dy, end.yaw - origin.yaw))
    if not rows:
        raise RuntimeError(f'no feasible random poke from the start of {scenario.name}')
    return PokeDataset(np.array(rows))
