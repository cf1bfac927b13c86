"""Planner parameters, with the defaults and ranges of config/planner.yaml (documented there)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from poke_interfaces_py.settings import SettingError, check_settings, setting


@dataclass(frozen=True)
class PlannerSettings:
    """Every tunable of the planners; see config/planner.yaml for their meaning."""

    goal_bias: float = setting(
        0.3,
        'probability that q_rand is the goal instead of a uniform sample of the table within '
        'robot 1\'s reach, in [0, 1]',
        0.0, 1.0, read_only=False)
    cone_half_angle_deg: float = setting(
        35.0,
        'half angle of the cone behind the object, seen from q_rand, in which contact points are '
        'kept (degrees, (0, 90])',
        0.1, 90.0)
    contour_samples: int = setting(
        24,
        'contour points sampled per extension, before the cone and corner filters',
        1, 1000)
    corner_margin: float = setting(
        0.01,
        'contact points closer than this to a corner of the object are dropped (m)',
        0.0, 0.1)
    d_extend: float = setting(
        0.03,
        'distance of the striking point outside the contour along the outward normal (m)',
        0.001, 0.2)
    speed_min: float = setting(
        0.3, 'slowest end-effector strike speed (m/s)',
        0.01, 3.0)
    speed_max: float = setting(
        1.0, 'fastest end-effector strike speed (m/s)',
        0.01, 3.0)
    speed_margin: float = setting(
        0.05,
        'fraction below the fastest feasible speed that planned strikes keep, so a poke '
        're-anchored to a slightly different resting pose stays within the joint limits',
        0.0, 0.5)
    speeds_per_point: int = setting(
        3,
        'strike speeds tried per kept contact point (the first is the fastest feasible one)',
        1, 100)
    goal_tolerance: float = setting(
        0.05,
        'goal region radius used when a request gives tolerance <= 0 (m)',
        0.001, 1.0)
    time_budget_s: float = setting(
        240.0,
        'wall-clock planning budget per request (s); TIMEOUT when it runs out',
        0.01, 86400.0, read_only=False)
    max_nodes: int = setting(
        5000,
        'node limit of the planning graph per request; NO_PLAN when it is reached',
        1, 10_000_000, read_only=False)
    seed: int = setting(
        0,
        'seed of the random generator; every request uses it, so the same request gives the same '
        'plan (set at run time, it seeds the search; the poke data set keeps the seed the node '
        'started with)',
        0, 2**31 - 1, read_only=False)
    yaw_weight: float = setting(
        0.2,
        'weight of the yaw difference in the SE(2) distance sqrt(dx^2 + dy^2 + (w dyaw)^2) '
        '(m/rad)',
        0.0, 10.0)
    sample_margin: float = setting(
        0.05,
        'uniform samples of q_rand keep this far inside the table edges (m)',
        0.0, 0.5)
    obstacle_clearance: float = setting(
        0.005,
        'the object footprint is grown by this much when tested against obstacles (m)',
        0.0, 0.1)
    arm_reach: float = setting(
        0.85,
        'reach of robot 1 from its base: starts whose nearest contour point is farther are '
        'refused (m)',
        0.1, 3.0)
    max_slide: float = setting(
        0.25,
        'farthest a single poke slides the object: goals farther than reach + this are refused '
        '(m)',
        0.01, 3.0)
    max_extension_failures: int = setting(
        8,
        'a node whose extension fails this many times in a row is no longer chosen as nearest',
        1, 10000)
    rollout_workers: int = setting(
        1,
        'processes that simulate an iteration\'s candidate pokes (each holds a PyBullet world); '
        '1 simulates them in the planning process',
        1, 64)
    robust_samples: int = setting(
        0,
        'object samples (friction, mass) drawn from the uncertainty of the object model, under '
        'which the last poke must land in the goal and a poke near the edge of the reach must '
        'not leave the object beyond it (if no plan passes, the nominal object\'s plan is '
        'returned, marked nominal_fallback); 0 plans for the nominal object only',
        0, 1000)
    robust_fraction: float = setting(
        0.9,
        'fraction of the object samples in which a last poke must land in the goal region '
        '(and a poke near the edge of the reach keep the object within it)',
        0.0, 1.0)
    robust_bracket: bool = setting(
        True,
        'a reach check (dead end) that needs every object sample passes once the samples of '
        'lowest and highest friction pass (a slide\'s length follows the friction and the reach '
        'is a disc: the samples between stop between those two); false simulates them all')
    robust_goal_margin: float = setting(
        0.0,
        'a last poke counts as landing in the goal region under a sample only this far inside '
        'it (m; at most half the tolerance), for what the samples leave out: tracker noise, '
        'friction that varies over the table, the error of the estimate',
        0.0, 1.0)
    robust_learnt_spread: float = setting(
        0.05,
        'relative spread of friction and mass at most assumed for a last poke that follows '
        'other pokes (the executor learns the object from them)',
        0.0, 10.0)
    robust_time_s: float = setting(
        20.0,
        'longest search (s) for a plan that passes the robustness checks; then the rest of the '
        'time budget plans for the nominal object (nominal_fallback)',
        0.0, 86400.0)
    # pokerrt_star and informed_pokerrt
    dataset_size: int = setting(
        300,
        'pokerrt_star and informed_pokerrt: random pokes simulated for the displacement data set',
        1, 100000)
    fastest_pokes: int = setting(
        60,
        'pokerrt_star and informed_pokerrt: pokes at speed_max simulated for the data set '
        'besides the random ones (uniform contour point)',
        0, 100000)
    # pokerrt_star only
    reconnect_tolerance: float = setting(
        0.02,
        'pokerrt_star only: a re-simulated poke becomes a node\'s new incoming edge '
        '(choose-parent, rewiring) if it lands within this distance of the node\'s position '
        '(m, at any yaw)',
        0.0, 1.0)
    reconnect_candidates: int = setting(
        4,
        'pokerrt_star only: neighbours re-simulated per new node for choose-parent, and again '
        'for rewiring',
        0, 1000)
    # informed_pokerrt only
    delta_q_proposals: int = setting(
        12,
        'informed_pokerrt only: data-set predictions re-simulated per extension (closest to '
        'q_rand, or fewest predicted pokes to go for the goal sample)',
        0, 1000)
    aim_attempts: int = setting(
        2,
        'informed_pokerrt only: re-aimed pokes simulated after a goal-expansion poke that '
        'stops near the goal (within 2 tolerances of its centre) without reaching it; 0: none',
        0, 100)
    informed_goal_bias: float = setting(
        0.5,
        'informed_pokerrt only: probability that q_rand is the goal, in [0, 1]; its goal '
        'samples run the informed best-first expansion',
        0.0, 1.0, read_only=False)
    refine_time_s: float = setting(
        2.0,
        'pokerrt_star and informed_pokerrt: longest time spent after the first solution '
        'looking for fewer pokes (s); the informed search stops sooner once the plan has as few '
        'pokes as the poke model predicts',
        0.0, 3600.0)
    refine_time_fraction: float = setting(
        0.5,
        'pokerrt_star and informed_pokerrt: the refinement lasts at most this fraction of the '
        'time the search took to find the first solution (and at most refine_time_s): the '
        'informed search\'s first plan is nearly always its best, so a quick first plan is '
        'not held back for seconds',
        0.0, 100.0)
    refine_goal_bias: float = setting(
        0.9,
        'informed_pokerrt only: informed_goal_bias while refining, in [0, 1]',
        0.0, 1.0)
    rewire_radius_fraction: float = setting(
        0.2,
        'informed_pokerrt only: rewiring radius as a fraction of the mean random-poke '
        'displacement',
        0.0, 10.0)
    rewire_yaw_weight: float = setting(
        0.0,
        'informed_pokerrt only: weight of the yaw difference (modulo a half turn) in the '
        'rewiring distance (m/rad); 0 prunes by position alone',
        0.0, 10.0)
    retry_rewire_yaw_weight: float = setting(
        0.1,
        'informed_pokerrt only: a search that reaches max_nodes without a plan starts over, for '
        'the time left, with this rewire_yaw_weight (equal to rewire_yaw_weight: no second '
        'search)',
        0.0, 10.0)
    dead_tree_restarts: int = setting(
        2,
        'informed_pokerrt only: times a search whose tree has no node left to extend, with '
        'time left and no plan, starts over with a new tree (0: it ends with NO_PLAN at once)',
        0, 100)
    restart_after_s: float = setting(
        40.0,
        'informed_pokerrt only: a search that has run this long (s) without a plan starts over '
        'with a new tree, each new one allowed twice as long as the one before (0: never; '
        'wall-clock, so a search that long depends on the machine as well as the seed)',
        0.0, 10000.0)
    reach_directions: float = setting(
        0.75,
        'informed_pokerrt only: share of the strike directions (at speed_min or faster) the arm '
        'must be able to make at a radius for it to count as within the poking reach, which '
        'the robustness checks keep the object within (dead ends)',
        0.05, 1.0)

    def __post_init__(self) -> None:
        check_settings(self)
        if self.speed_min > self.speed_max:
            raise SettingError(f'need speed_min <= speed_max, got {self.speed_min}, '
                               f'{self.speed_max}')

    @property
    def cone_half_angle(self) -> float:
        return math.radians(self.cone_half_angle_deg)
