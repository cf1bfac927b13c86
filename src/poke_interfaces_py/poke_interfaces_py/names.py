"""Topic, service and frame names of the poke stack (SPEC §5), and its status vocabulary.

Nodes use these constants instead of string literals, so a name is spelled in one place.
Names are absolute: they do not move when a node is started in a namespace.
"""
from __future__ import annotations

WORLD_FRAME = 'world'
"""The frame of every pose (REP 103; origin at robot 1's base on the table plane)."""

# Topics and services of SPEC §5.
GOAL_TOPIC = '/poke/goal'
OBJECT_POSE_TOPIC = '/poke/object_pose'
JOINT_STATES_TOPIC = '/joint_states'
PLAN_POKE_SERVICE = '/poke_planner/plan_poke'
PLANNER_PATH_TOPIC = '/poke_planner/path'
PLANNER_POKE_SEQUENCE_TOPIC = '/poke_planner/poke_sequence'
PLANNER_STATUS_TOPIC = '/poke_planner/status'
PLANNER_GRAPH_TOPIC = '/poke_planner/graph'
EXECUTOR_STATUS_TOPIC = '/poke_executor/status'
EXECUTOR_CANCEL_SERVICE = '/poke_executor/cancel'
SIM_RESET_SERVICE = '/poke_sim/reset'
# SPEC §5's additions: planning can be abandoned; every node reports its health (REP 107);
# the sim bridge shows its scene and the object to RViz.
PLANNER_CANCEL_SERVICE = '/poke_planner/cancel'
DIAGNOSTICS_TOPIC = '/diagnostics'
SCENE_TOPIC = '/poke_sim/scene'
OBJECT_MARKER_TOPIC = '/poke_sim/object_marker'
# ROS 2's own topics a bag of a run holds too: every node's log lines; the simulated time.
ROSOUT_TOPIC = '/rosout'
CLOCK_TOPIC = '/clock'

# The executor <-> arm driver seam (see `poke_interfaces_py.strike_interface`).
STRIKE_TOPIC = '/poke_sim/strike'
STRIKE_STATUS_TOPIC = '/poke_sim/strike_status'

TOPICS = (
    GOAL_TOPIC, OBJECT_POSE_TOPIC, JOINT_STATES_TOPIC,
    PLANNER_PATH_TOPIC, PLANNER_POKE_SEQUENCE_TOPIC, PLANNER_STATUS_TOPIC, PLANNER_GRAPH_TOPIC,
    EXECUTOR_STATUS_TOPIC, STRIKE_TOPIC, STRIKE_STATUS_TOPIC, DIAGNOSTICS_TOPIC,
    ROSOUT_TOPIC,
    CLOCK_TOPIC,
    SCENE_TOPIC, OBJECT_MARKER_TOPIC,
)
SERVICES = (PLAN_POKE_SERVICE, EXECUTOR_CANCEL_SERVICE, SIM_RESET_SERVICE,
            PLANNER_CANCEL_SERVICE)

# planner_node's health message on DIAGNOSTICS_TOPIC (with `request_id` while planning).
PLANNER_IDLE, PLANNER_PLANNING = 'idle', 'planning'

# DiagnosticStatus.name of each status stream.
PLANNER_STATUS_NAME = 'poke_planner'
EXECUTOR_STATUS_NAME = 'poke_executor'
STRIKE_STATUS_NAME = 'poke_strike'

# Keys every status of a stream carries in `values`, in publication order.
PLANNER_STATUS_KEYS = ('result', 'reason', 'planning_time_s', 'num_pokes', 'num_nodes')
EXECUTOR_STATUS_KEYS = (
    'state', 'reason', 'pokes_executed', 'replans',
    'planning_time_s', 'execution_time_s', 'position_error_m', 'yaw_error_rad',
)
STRIKE_STATUS_KEYS = ('strike_id', 'state', 'reason')
STRIKE_FINAL_POSE_KEYS = ('object_x', 'object_y', 'object_yaw')
"""Optional keys of a DONE strike status: the object's resting pose in `world`."""
