"""The poke stack's contract: names, QoS profiles, domain types, message conversions, checks.

The main names are importable from the package itself (`from poke_interfaces_py import
PlanarPose, plan_to_path`). Each is loaded from its module on first use, so that a ROS-free
library importing only domain types loads neither message packages nor rclpy (`qos`).
"""
from __future__ import annotations

import importlib

_EXPORTS = {
    'domain': (
        'ExecutorState', 'Level', 'PlanarPose', 'PlanResult', 'PokeAction', 'PokePlan',
        'Status', 'StrikeState', 'quaternion_yaw', 'wrap_angle',
    ),
    'names': (
        'WORLD_FRAME', 'GOAL_TOPIC', 'OBJECT_POSE_TOPIC', 'JOINT_STATES_TOPIC',
        'PLAN_POKE_SERVICE', 'PLANNER_PATH_TOPIC', 'PLANNER_POKE_SEQUENCE_TOPIC',
        'PLANNER_STATUS_TOPIC', 'PLANNER_GRAPH_TOPIC', 'EXECUTOR_STATUS_TOPIC',
        'EXECUTOR_CANCEL_SERVICE', 'SIM_RESET_SERVICE', 'STRIKE_TOPIC', 'STRIKE_STATUS_TOPIC',
        'PLANNER_STATUS_KEYS', 'EXECUTOR_STATUS_KEYS', 'STRIKE_STATUS_KEYS',
    ),
    'qos': ('LATCHED', 'STATUS', 'POSE_STREAM', 'COMMAND', 'qos_for'),
    'validation': (
        'ContractError', 'validate_pose_stamped', 'validate_tolerance',
    ),
    'conversions': (
        'yaw_to_quaternion', 'quaternion_to_yaw', 'planar_pose_to_pose_stamped',
        'pose_stamped_to_planar_pose', 'plan_to_path', 'path_to_poses',
        'plan_to_poke_sequence', 'poke_sequence_to_actions', 'status_to_diagnostic',
        'diagnostic_to_status', 'planner_status', 'executor_status', 'float_value',
        'int_value', 'bool_value', 'stamp_to_ns', 'ns_to_stamp',
    ),
    'strike_interface': (
        'strike_to_msg', 'msg_to_strike', 'strike_status', 'strike_id_of', 'strike_state_of',
        'final_pose_of', 'refused_status', 'refusal_of', 'StrikeRefusal',
    ),
}
_MODULE_OF = {name: module for module, exported in _EXPORTS.items() for name in exported}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> object:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(importlib.import_module(f'{__name__}.{module}'), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
