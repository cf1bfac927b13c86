"""The push baseline: the Two-Level Push Planner (Zito et al., 2012) on this project's
forward model, the one the paper compares poking with (SPEC §8).

Level one is a global RRT over resting object poses (x, y, yaw): q_rand goal-biased, the
nearest node, the resulting pose closest to q_rand joins the tree, until a pose is in the goal
region. That is PokeRRT's search (`PokeRRT.grow`, `extend`, the tree, the sampler, validity
and the robustness checks), reused as it is. Level two, the local planner, is what differs:
from the nearest node it samples quasi-static pushes instead of strikes. Contact points come
from the far side of the object from q_rand (PokeRRT's cone and corner filters); each is
pushed along its inward normal from `standoff` outside the contour, at `speed`, through a
distance that would carry the object to q_rand's projection on the push line, and through
one drawn at random, both within [min_distance, max_distance]. Pushes whose hand would sweep
over an obstacle's footprint (the calibrated hand bar of `HandClearance`, moved along the
push) are dropped before the simulator is asked; the simulator checks the whole path of the
hand (IK and collisions from the descent to the lift, joint limits) and simulates the push
with the hand in contact throughout (`poke_sim_bridge.push`). A push that loses contact is
no push, and is rejected like one that hits something.

A push moves the object only as far as the hand goes: the object can end no farther from
robot 1 than a contour point within the arm's reach, plus the hand's lead (HAND_LEAD), so
goals beyond that are refused at once (INVALID_GOAL).

The ROS nodes carry pokes only (PokeAction messages): `plans_pokes` is False, so
planner_node refuses this planner; the table benchmark's closed loop runs it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.domain import PlanarPose, PushAction
from poke_interfaces_py.geometry import make_push
from poke_interfaces_py.scenario import Scenario
from poke_planner.planning.actions import candidate_contacts
from poke_planner.planning.models.hand_clearance import FOLLOW_THROUGH, HandClearance
from poke_planner.planning.pokerrt import PokeRRT
from poke_planner.planning.propagator import PropagatorFactory
from poke_planner.planning.settings import PlannerSettings

HAND_LEAD = 0.025
"""m: how far the hand's front leads its point between the fingertips (a push of d moves the
object about d + this: measured 1.1 cm on the 5 cm box, 2.1 cm on S4's 11 cm box, which the
hand's body meets first): the farthest a push moves the object beyond its contact point's
reach, with a margin."""


@dataclass(frozen=True)
class PushSampling:
    """The local planner's pushes. 5 cm/s is quasi-static: the 87 g box on μ 0.3, let go at
    that speed, would slide 0.4 mm."""

    speed: float = 0.05  # m/s of the hand while it pushes
    standoff: float = 0.03  # m outside the contour where the hand comes down (at 0.02 the
    # hand's body meets S4's 11 cm box)
    min_distance: float = 0.02  # m of hand travel past the contact point, at least
    max_distance: float = 0.12  # and at most
    contacts: int = 3  # contact points pushed per extension (two distances each)


class TwoLevelPush(PokeRRT):
    """PokeRRT's global search over poses with a local planner of quasi-static pushes."""

    name = 'push'
    plans_pokes = False
    action_name = 'push'
    sampling = PushSampling()

    def __init__(self, scenario: Scenario, propagators: PropagatorFactory,
                 settings: PlannerSettings = PlannerSettings()) -> None:
        super().__init__(scenario, propagators, settings)
        # The hand bar from BEHIND behind the approach point to FOLLOW_THROUGH past the
        # contact point, moved along the push in steps no longer than the bar.
        self.hand_clearance = HandClearance(scenario.static_boxes(), self.sampling.standoff)
        self._sweep_step = self.sampling.standoff + FOLLOW_THROUGH

    def max_travel(self) -> float:
        """A push moves the object no farther than its hand goes, and the hand's front leads
        it."""
        return HAND_LEAD

    def candidate_actions(self, pose: PlanarPose, target: PlanarPose,
                          rng: np.random.Generator) -> list[PushAction]:
        """Pushes from `sampling.contacts` cone-filtered contact points, each through the
        distance towards q_rand and through a random one; those whose hand sweeps over an
        obstacle dropped."""
        s, object_ = self.sampling, self.scenario.object
        contacts = candidate_contacts(pose, target, object_.size, self.settings, rng)[:s.contacts]
        pushes = []
        for point, normal in contacts:
            towards = (target.x - pose.x) * -normal[0] + (target.y - pose.y) * -normal[1]
            for distance in (towards, float(rng.uniform(s.min_distance, s.max_distance))):
                pushes.append(make_push(point, normal, s.standoff,
                                        min(max(distance, s.min_distance), s.max_distance),
                                        s.speed, object_.half_height))
        return [push for push in pushes if not self._sweep_blocked(push)]

    def _sweep_blocked(self, push: PushAction) -> bool:
        """Whether the hand bar, moved from the approach point to the end of the push, meets
        an obstacle's footprint."""
        steps = math.ceil(push.distance / self._sweep_step)
        along = np.arange(steps + 1) * (push.distance / max(steps, 1))
        xs = push.approach_point[0] + along * push.direction[0]
        ys = push.approach_point[1] + along * push.direction[1]
        return bool(self.hand_clearance.blocked(xs, ys, push.direction_yaw).any())
