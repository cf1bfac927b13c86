"""Franka Panda kinematics on a PyBullet client: FK, damped-least-squares IK, Jacobians.

PyBullet's built-in IK stalls at 1-2 mm with null-space terms and costs about 1 ms per call;
a DLS loop over PyBullet's own FK and Jacobian reaches 0.2 mm in about five iterations and
lets us clamp to joint limits and stay deterministic (the seed is always explicit).
"""
from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pybullet as pb
import pybullet_data

from poke_interfaces_py.domain import wrap_angle

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
EE_LINK = 11  # panda_grasptarget, between the fingertips
NUM_MOVABLE = 9  # calculateJacobian wants all movable joints: 7 arm + 2 fingers
# A tucked configuration with the hand high above the base, clear of the table.
STOW_CONFIGURATION = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
# A comfortable elbow-up posture used to seed IK; joint 1 is turned towards the target.
IK_SEED = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])


def hand_down_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Orientation of the hand pointing down with its yaw along the strike direction."""
    return pb.getQuaternionFromEuler([math.pi, 0.0, yaw])


@dataclass(frozen=True)
class IkSettings:
    """Damped-least-squares IK settings: accuracy thresholds and iteration cap."""

    position_tolerance: float = 5e-4
    orientation_tolerance: float = 5e-3
    max_iterations: int = 40
    damping: float = 0.05


class PandaArm:
    """One Panda arm in a PyBullet world, with the kinematic queries a poke needs."""

    def __init__(self, client: int, base: tuple[float, float, float],
                 ik: IkSettings = IkSettings()) -> None:
        self.client = client
        self.base = base
        self.ik_settings = ik
        position = [base[0], base[1], 0.0]
        orientation = pb.getQuaternionFromEuler([0.0, 0.0, base[2]])
        self.body = pb.loadURDF(
            f'{pybullet_data.getDataPath()}/franka_panda/panda.urdf', position, orientation,
            useFixedBase=True, physicsClientId=client)
        info = [pb.getJointInfo(self.body, j, physicsClientId=client) for j in ARM_JOINTS]
        self.lower_limits = np.array([i[8] for i in info])
        self.upper_limits = np.array([i[9] for i in info])
        self.torque_limits = np.array([i[10] for i in info])
        self.velocity_limits = np.array([i[11] for i in info])
        self.finger_upper_limit = pb.getJointInfo(self.body, FINGER_JOINTS[0],
                                                  physicsClientId=client)[9]
        c, s = math.cos(base[2]), math.sin(base[2])
        self._base_rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.stow()

    # --- configuration -------------------------------------------------------------------
    def set_configuration(self, q: np.ndarray) -> None:
        """Teleport the arm to `q` at rest, fingers closed, motors holding still."""
        self._set_arm_joints(q)
        for joint in FINGER_JOINTS:
            pb.resetJointState(self.body, joint, 0.0, 0.0, physicsClientId=self.client)
        self.command_velocities(np.zeros(len(ARM_JOINTS)))

    def _set_arm_joints(self, q: np.ndarray) -> None:
        """Teleport only the seven arm joints (the IK loop's inner step)."""
        for joint, angle in zip(ARM_JOINTS, q):
            pb.resetJointState(self.body, joint, float(angle), 0.0, physicsClientId=self.client)

    def stow(self) -> None:
        """Teleport the arm to its stowed configuration, out of the way of the object."""
        self.set_configuration(STOW_CONFIGURATION)

    def configuration(self) -> np.ndarray:
        return self.joint_state()[0]

    @contextlib.contextmanager
    def kept_still(self) -> Iterator[None]:
        """Put the arm back where it was after the block: IK queries teleport it."""
        resting = self.configuration()
        try:
            yield
        finally:
            self.set_configuration(resting)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint positions (rad) and velocities (rad/s) at the current state."""
        states = pb.getJointStates(self.body, ARM_JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def command_velocities(self, qd: np.ndarray) -> None:
        """Joint-velocity control with the URDF torque limits as motor forces."""
        pb.setJointMotorControlArray(
            self.body, ARM_JOINTS, pb.VELOCITY_CONTROL, targetVelocities=[float(v) for v in qd],
            forces=[float(f) for f in self.torque_limits], physicsClientId=self.client)

    def command_positions(self, q: np.ndarray) -> None:
        """Joint-position control towards `q` with the URDF torque limits as motor forces."""
        pb.setJointMotorControlArray(
            self.body, ARM_JOINTS, pb.POSITION_CONTROL, targetPositions=[float(v) for v in q],
            forces=[float(f) for f in self.torque_limits], physicsClientId=self.client)

    # --- fingers ---------------------------------------------------------------------------
    def set_finger_limit(self, upper: float) -> None:
        """Let each finger open up to `upper` (m of joint travel; the URDF's is
        `finger_upper_limit`, 0.04)."""
        for joint in FINGER_JOINTS:
            pb.changeDynamics(self.body, joint, jointLowerLimit=0.0, jointUpperLimit=upper,
                              physicsClientId=self.client)

    def set_fingers(self, position: float) -> None:
        """Teleport both fingers to `position` (m of joint travel each) at rest."""
        for joint in FINGER_JOINTS:
            pb.resetJointState(self.body, joint, position, 0.0, physicsClientId=self.client)

    def command_fingers(self, position: float, force: float, speed: float) -> None:
        """Position control of both fingers towards `position`, pressing with at most `force`
        (N) and moving at most at `speed` (m/s)."""
        for joint in FINGER_JOINTS:
            pb.setJointMotorControl2(self.body, joint, pb.POSITION_CONTROL,
                                     targetPosition=position, force=force, maxVelocity=speed,
                                     physicsClientId=self.client)

    def finger_positions(self) -> np.ndarray:
        states = pb.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    # --- kinematics ----------------------------------------------------------------------
    def ee_pose(self) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """End-effector (grasp target) position and orientation at the current state."""
        state = pb.getLinkState(self.body, EE_LINK, computeForwardKinematics=True,
                                physicsClientId=self.client)
        return np.array(state[4]), state[5]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x 7 world-frame Jacobian (linear; angular) of the end effector at `q`.

        PyBullet expresses calculateJacobian in the base frame; we rotate it by the base yaw.
        """
        joints = [float(v) for v in q] + [0.0, 0.0]
        zeros = [0.0] * NUM_MOVABLE
        linear, angular = pb.calculateJacobian(self.body, EE_LINK, [0.0, 0.0, 0.0], joints,
                                               zeros, zeros, physicsClientId=self.client)
        rotation = self._base_rotation
        return np.vstack([rotation @ np.asarray(linear)[:, :7],
                          rotation @ np.asarray(angular)[:, :7]])

    def joint_velocities_for(self, q: np.ndarray, ee_velocity: np.ndarray) -> np.ndarray:
        """Joint velocities J^+ [v; 0] that move the end effector at `ee_velocity` without turning."""
        twist = np.concatenate([ee_velocity, np.zeros(3)])
        return np.linalg.pinv(self.jacobian(q)) @ twist

    def velocity_limit_ratio(self, qd: np.ndarray) -> float:
        """max_i |qd_i| / limit_i: above 1 means the motion exceeds a joint velocity limit."""
        return float(np.max(np.abs(qd) / self.velocity_limits))

    def solve_ik(self, position: np.ndarray, yaw: float,
                 seed: np.ndarray | None = None) -> np.ndarray | None:
        """Joint angles putting the hand, pointing down with `yaw`, at `position`; None if unreachable.

        Leaves the arm at the solution (or wherever the search ended).
        """
        target_orientation = hand_down_quaternion(yaw)
        if seed is None:
            seed = IK_SEED.copy()
            seed[0] = wrap_angle(math.atan2(position[1] - self.base[1],
                                            position[0] - self.base[0]) - self.base[2])
        q = np.clip(seed, self.lower_limits, self.upper_limits)
        s = self.ik_settings
        for _ in range(s.max_iterations):
            self._set_arm_joints(q)
            current, orientation = self.ee_pose()
            error = np.concatenate([position - current,
                                    _rotation_error(target_orientation, orientation)])
            if (np.linalg.norm(error[:3]) < s.position_tolerance
                    and np.linalg.norm(error[3:]) < s.orientation_tolerance):
                return q
            jac = self.jacobian(q)
            step = jac.T @ np.linalg.solve(jac @ jac.T + s.damping ** 2 * np.eye(6), error)
            q = np.clip(q + step, self.lower_limits, self.upper_limits)
        return None


def _rotation_error(target: tuple, current: tuple) -> np.ndarray:
    """Rotation vector taking `current` to `target` (world frame)."""
    _, inverse = pb.invertTransform([0.0, 0.0, 0.0], current)
    _, delta = pb.multiplyTransforms([0.0, 0.0, 0.0], target, [0.0, 0.0, 0.0], inverse)
    axis, angle = pb.getAxisAngleFromQuaternion(delta)
    if angle > math.pi:
        angle -= 2.0 * math.pi
    return np.asarray(axis) * angle
