"""informed PokeRRT's models of pokes, built from the simulator once and cached on disk.

- The random-poke data set: what displacement each of `dataset_size` random pokes (contour
  point, speed) causes. Informed PokeRRT uses it twice: the rewiring radius r is
  the mean displacement of random pokes, and Δq proposals predict where a poke will take the
  object before the poke is simulated. Entries are in the object's frame (contour arc length,
  speed → dx, dy, dyaw), so they transfer to any resting pose. Each poke is simulated on a
  table without obstacles with the object placed so that the strike runs across robot 1's
  reach, where the arm reaches every speed of the range: the set covers the pokes the arm can
  make anywhere, not only those it can make from the start.
- The strike speed map (`StrikeSpeedMap`): the fastest strike the arm can make by where and
  in which direction it strikes.

Building both costs a few seconds, so they are cached under $POKERRT_CACHE_DIR (default
~/.cache/pokerrt), keyed by everything that shapes them.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PokeAction
from poke_interfaces_py.scenario import Scenario
from poke_interfaces_py.geometry import contour_point, make_poke, perimeter
from poke_planner.planning.models.strike_speed_map import StrikeSpeedMap
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.rollouts import Rollouts
from poke_planner.planning.settings import PlannerSettings

DATASET_VERSION = 3  # 3: a sixth column marks the fastest pokes
SPEED_MAP_VERSION = 2
STRIKE_RADIUS = 0.55  # m from robot 1's base: strikes across the reach there reach 1.2 m/s
STRIKE_HEIGHT_STEP = 0.005
"""Strike heights share a speed map within this band (m). Measured on the map's 1296 cells:
5 mm apart, the limits differ by a median 0.002 m/s and a 90th percentile 0.02-0.03 m/s;
15 mm apart, by 0.008 and 0.11 m/s. Maps are rankings: the simulator checks every poke."""


@dataclass(frozen=True)
class PokeDataset:
    """Rows of (arc length s, speed, dx, dy, dyaw, fastest) with displacements in the object
    frame; `fastest` is 1 for the extra pokes at the top speed, 0 for the random ones."""

    rows: np.ndarray
    size: tuple[float, ...]  # the object's size, which the arc lengths refer to

    @property
    def mean_displacement(self) -> float:
        """The journal's r: the mean displacement of the random pokes."""
        return float(np.mean(self._displacements[self.rows[:, 5] == 0.0]))

    @property
    def max_displacement(self) -> float:
        return float(np.max(self._displacements))

    @functools.cached_property
    def _displacements(self) -> np.ndarray:
        return np.hypot(self.rows[:, 2], self.rows[:, 3])

    @functools.cached_property
    def _contacts(self) -> np.ndarray:
        """(contact x, contact y, normal x, normal y) of every row in the object frame."""
        origin = PlanarPose(0.0, 0.0, 0.0)
        return np.array([(*point, *normal) for point, normal, _ in
                         (contour_point(origin, self.size, float(s)) for s in self.rows[:, 0])])

    def predict(self, pose: PlanarPose) -> np.ndarray:
        """Predicted resting (x, y, yaw) of every entry applied at `pose`, shape (n, 3)."""
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy, dyaw = self.rows[:, 2], self.rows[:, 3], self.rows[:, 4]
        return np.column_stack([pose.x + c * dx - s * dy, pose.y + s * dx + c * dy, pose.yaw + dyaw])

    def action(self, row: int, pose: PlanarPose, d_extend: float, height: float) -> PokeAction:
        """Entry `row`'s poke applied to the object resting at `pose`."""
        point, normal, _ = contour_point(pose, self.size, float(self.rows[row, 0]))
        return make_poke(point, normal, float(self.rows[row, 1]), d_extend, height)

    def strikes(self, pose: PlanarPose, d_extend: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World striking point (x, y) and strike direction yaw of every entry at `pose`."""
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        px, py, nx, ny = self._contacts.T
        wx, wy = c * nx - s * ny, s * nx + c * ny  # outward normal in the world
        striking_x = pose.x + c * px - s * py + d_extend * wx
        striking_y = pose.y + s * px + c * py + d_extend * wy
        return striking_x, striking_y, np.arctan2(-wy, -wx)


def load_or_generate(scenario: Scenario, settings: PlannerSettings,
                     rollouts: Rollouts) -> PokeDataset:
    """The cached data set for this scenario's object and these settings, generated if absent."""
    payload = {'object': _object_payload(scenario), 'robot': scenario.poking_robot.base,
               'size': settings.dataset_size, 'seed': settings.seed,
               'd_extend': settings.d_extend, 'corner_margin': settings.corner_margin,
               'speeds': (settings.speed_min, settings.speed_max),
               'fastest': settings.fastest_pokes}
    rows = _cached('pokes', DATASET_VERSION, payload,
                   lambda: generate(scenario, settings, rollouts).rows)
    return PokeDataset(rows, scenario.object.size)


def load_or_compute_speed_map(scenario: Scenario, settings: PlannerSettings,
                              propagators: PropagatorFactory) -> StrikeSpeedMap:
    """The cached strike speed map of robot 1 at this scenario's strike height, rounded to
    STRIKE_HEIGHT_STEP: the map is a property of the arm, shared by every object whose half
    height falls in the same band, so a new object rarely pays for one."""
    base = scenario.poking_robot.base
    height = round(round(scenario.object.half_height / STRIKE_HEIGHT_STEP) * STRIKE_HEIGHT_STEP, 6)
    payload = {'robot': base, 'height': height, 'd_extend': settings.d_extend}
    size = (*scenario.object.size[:2], 2.0 * height)
    banded = dataclasses.replace(scenario, object=dataclasses.replace(scenario.object, size=size))
    speeds = _cached('strike-speeds', SPEED_MAP_VERSION, payload,
                     lambda: StrikeSpeedMap.compute(banded, settings.d_extend, propagators).speeds)
    return StrikeSpeedMap(base, speeds)


def generate(scenario: Scenario, settings: PlannerSettings, rollouts: Rollouts) -> PokeDataset:
    """Simulate `dataset_size` random pokes (uniform contour point and speed) and
    `fastest_pokes` more at the top speed, each struck across the arm's reach on the table
    without obstacles (on every rollout worker). The fastest are the pokes that carry the
    object farthest, through a tunnel or past an obstacle in one go; uniform speeds alone
    leave few of them near the top."""
    rng = np.random.default_rng(settings.seed)
    size, height = scenario.object.size, scenario.object.half_height
    base = scenario.poking_robot.base
    pokes: list[tuple[float, float, bool, PlanarPose, PokeAction]] = []
    for i in range(settings.dataset_size + settings.fastest_pokes):
        s = float(rng.uniform(0.0, perimeter(size)))
        speed = float(rng.uniform(settings.speed_min, settings.speed_max))
        fastest = i >= settings.dataset_size
        if fastest:
            speed = settings.speed_max
        point, normal, corner_distance = contour_point(PlanarPose(0.0, 0.0, 0.0), size, s)
        if corner_distance < settings.corner_margin:
            continue
        start = _pose_striking_across(point, normal, base, settings.d_extend)
        contact, world_normal, _ = contour_point(start, size, s)
        pokes.append((s, speed, fastest, start,
                      make_poke(contact, world_normal, speed, settings.d_extend, height)))
    outcomes = rollouts.outcomes([(start, action) for *_, start, action in pokes], bare=True)
    rows = []
    for (s, speed, fastest, start, _), outcome in zip(pokes, outcomes):
        if not outcome.ok:
            continue
        end = outcome.final_pose
        c, si = math.cos(start.yaw), math.sin(start.yaw)
        dx, dy = end.x - start.x, end.y - start.y
        rows.append((s, speed, c * dx + si * dy, -si * dx + c * dy, end.yaw - start.yaw,
                     float(fastest)))
    if not rows:
        raise RuntimeError(f'no feasible random poke for the object of {scenario.name}')
    return PokeDataset(np.array(rows), size)


def _pose_striking_across(point: tuple[float, float], normal: tuple[float, float],
                          base: tuple[float, float, float], d_extend: float) -> PlanarPose:
    """The object pose at which the poke at object-frame `point` (outward `normal`) starts
    STRIKE_RADIUS in front of the base and strikes across the reach (+90° from the ray)."""
    ray = base[2]
    yaw = ray + math.pi / 2.0 - math.atan2(-normal[1], -normal[0])
    c, s = math.cos(yaw), math.sin(yaw)
    striking = (base[0] + STRIKE_RADIUS * math.cos(ray), base[1] + STRIKE_RADIUS * math.sin(ray))
    direction = (-math.sin(ray), math.cos(ray))  # across the reach, in the world
    contact = (striking[0] + d_extend * direction[0], striking[1] + d_extend * direction[1])
    return PlanarPose(contact[0] - (c * point[0] - s * point[1]),
                      contact[1] - (s * point[0] + c * point[1]), yaw)


def _object_payload(scenario: Scenario) -> dict:
    return {'object': asdict(scenario.object) | {'start': None},
            'table_friction': scenario.table.friction}


def cache_dir() -> Path:
    return Path(os.environ.get('POKERRT_CACHE_DIR', Path.home() / '.cache' / 'pokerrt'))


def _cached(prefix: str, version: int, payload: dict,
            build: Callable[[], np.ndarray]) -> np.ndarray:
    """The array cached for `payload` in format `version`, built and stored if absent."""
    text = json.dumps({'version': version, **payload}, sort_keys=True, default=str)
    path = cache_dir() / f'{prefix}-{hashlib.sha256(text.encode()).hexdigest()[:16]}.npy'
    if path.exists():
        return np.load(path)
    array = build()
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(f'.{os.getpid()}.tmp.npy')
    np.save(temporary, array)
    os.replace(temporary, path)  # atomic: concurrent workers never read half a file
    return array
