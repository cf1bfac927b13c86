"""Reasons that more than one module states or checks for, spelled in one place.

A reason is a sentence for people; code decides by status words and values (`result`,
`busy`, `refusal`, executor states), never by a reason's text. These constants exist so that
the nodes that say them and the tests that expect them agree on the words.
"""
from __future__ import annotations

from poke_interfaces_py.names import (
    EXECUTOR_CANCEL_SERVICE, OBJECT_POSE_TOPIC, PLANNER_CANCEL_SERVICE,
)

PLANNER_BUSY = 'planner is busy with another request'
"""planner_node's INVALID_REQUEST while it plans another request (its status has busy=true)."""

PLANNER_NO_POSE = f'no object pose received yet on {OBJECT_POSE_TOPIC}'
"""planner_node's INVALID_START for a request 'from the latest pose' before any arrived."""

PLANNING_CANCELED = f'the request was abandoned on {PLANNER_CANCEL_SERVICE}'
"""planner_node's NO_PLAN (status `canceled` true) of a request a client canceled."""

GOAL_PREEMPTED = 'preempted by a new goal'
"""executor_node's CANCELED of a goal that a newer goal replaced."""

GOAL_CANCELED = f'canceled on {EXECUTOR_CANCEL_SERVICE}'
"""executor_node's CANCELED of a goal stopped through its cancel service."""

SIM_BUSY = 'busy'
"""The start of the sim bridge's refusals while a strike or reset is in progress (also the
message of a refused /poke_sim/reset, a Trigger, whose only other field is `success`)."""
