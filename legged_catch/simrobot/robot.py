"""ANYmal C in C MuJoCo, driven by joint position targets through the project's actuator models."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import torch

from legged_catch.actuators import Actuator
from legged_catch.onboard.messages import ImuSample, Pose, RobotState

GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])


# MuJoCo cameras look along -z with y up; the event camera frame is OpenCV's (x right, y down, z forward).
_MUJOCO_TO_OPENCV_CAMERA = np.diag([1.0, -1.0, -1.0])


def camera_mount(model: mujoco.MjModel, camera_name: str = "event_camera") -> np.ndarray:
    """T_base_camera (OpenCV axes) of an MJCF camera fixed to the floating base."""
    camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera_name)
    if camera < 0:
        raise ValueError(f"the robot MJCF has no camera named {camera_name!r}")
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, model.cam_quat[camera])
    transform = np.eye(4)
    transform[:3, :3] = rotation.reshape(3, 3) @ _MUJOCO_TO_OPENCV_CAMERA
    transform[:3, 3] = model.cam_pos[camera]
    return transform


def _quat_of_matrix(rotation: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation).reshape(-1))
    return quat


@dataclass(frozen=True)
class RobotSnapshot:
    """Everything that decides the robot's next steps: MuJoCo's integration state, the drive's targets and
    the actuator model's memory (a copy)."""

    physics: np.ndarray
    targets: np.ndarray
    actuator: Actuator


_INTEGRATION_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class MujocoRobot:
    """One floating-base robot: reset to a stance, step with targets, report what the robot PC sees.

    Joints are found by name and driven through their motor actuators (torque = ctrl), so the
    MJCF's joint order need not match the policy's.
    """

    def __init__(self, mjcf_path: str | Path, joint_names: tuple[str, ...], actuator: Actuator,
                 camera_name: str = "event_camera", spawn_height: float = 0.6):
        mjcf_path = Path(mjcf_path)
        if not mjcf_path.is_file():
            raise FileNotFoundError(f"robot MJCF not found: {mjcf_path}")
        self.model = mujoco.MjModel.from_xml_path(str(mjcf_path))
        self.data = mujoco.MjData(self.model)
        self.actuator, self.spawn_height = actuator, spawn_height
        free = [j for j in range(self.model.njnt) if self.model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            raise ValueError(f"{mjcf_path}: expected one free joint (the floating base), found {len(free)}")
        self.base_body = self.model.jnt_bodyid[free[0]]
        self.T_base_camera = camera_mount(self.model, camera_name)
        self.base_qpos, self.base_qvel = self.model.jnt_qposadr[free[0]], self.model.jnt_dofadr[free[0]]
        joint_ids = [self._joint_id(mjcf_path, name) for name in joint_names]
        self.qpos_idx = np.array([self.model.jnt_qposadr[j] for j in joint_ids])
        self.qvel_idx = np.array([self.model.jnt_dofadr[j] for j in joint_ids])
        self.ctrl_idx = np.array([self._motor_of(mjcf_path, j, name) for j, name in zip(joint_ids, joint_names)])
        self.targets = np.zeros(len(joint_names))

    def _joint_id(self, path: Path, name: str) -> int:
        joint = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if joint < 0:
            raise ValueError(f"{path}: no joint named {name!r}")
        return joint

    def _motor_of(self, path: Path, joint: int, name: str) -> int:
        for act in range(self.model.nu):
            if self.model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT and self.model.actuator_trnid[act, 0] == joint:
                if self.model.actuator_biastype[act] != mujoco.mjtBias.mjBIAS_NONE:
                    raise ValueError(f"{path}: actuator of {name!r} is not a torque motor")
                return act
        raise ValueError(f"{path}: no actuator drives joint {name!r}")

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def t_us(self) -> int:
        return int(round(self.data.time * 1e6))

    def reset(self, joint_pos: np.ndarray, time_s: float) -> None:
        """Stand the robot at the origin, level, ``spawn_height`` up, with the given joints, at ``time_s``."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.time = time_s
        self.data.qpos[self.base_qpos:self.base_qpos + 7] = [0, 0, self.spawn_height, 1, 0, 0, 0]
        self.data.qpos[self.qpos_idx] = joint_pos
        self.targets = np.asarray(joint_pos, dtype=np.float64).copy()
        self.actuator.reset(torch.arange(1))
        mujoco.mj_forward(self.model, self.data)

    def snapshot(self) -> RobotSnapshot:
        physics = np.empty(mujoco.mj_stateSize(self.model, _INTEGRATION_STATE))
        mujoco.mj_getState(self.model, self.data, physics, _INTEGRATION_STATE)
        return RobotSnapshot(physics, self.targets.copy(), copy.deepcopy(self.actuator))

    def restore(self, snapshot: RobotSnapshot, time_s: float) -> None:
        """Put the robot back into ``snapshot``'s state, with the clock at ``time_s`` (the dynamics do not
        depend on the time, and the clock must not run back for the runner's streams)."""
        mujoco.mj_setState(self.model, self.data, snapshot.physics, _INTEGRATION_STATE)
        self.data.time = time_s
        self.targets = snapshot.targets.copy()
        self.actuator = copy.deepcopy(snapshot.actuator)
        mujoco.mj_forward(self.model, self.data)

    def step(self) -> None:
        """One physics step toward the current ``targets``."""
        q = torch.as_tensor(self.data.qpos[self.qpos_idx], dtype=torch.float32).unsqueeze(0)
        qd = torch.as_tensor(self.data.qvel[self.qvel_idx], dtype=torch.float32).unsqueeze(0)
        target = torch.as_tensor(self.targets, dtype=torch.float32).unsqueeze(0)
        self.data.ctrl[self.ctrl_idx] = self.actuator.compute(target, q, qd)[0].numpy()
        mujoco.mj_step(self.model, self.data)

    # ---- what the robot PC sees -------------------------------------------------------------------
    @property
    def T_world_base(self) -> np.ndarray:
        transform = np.eye(4)
        transform[:3, :3] = self.data.xmat[self.base_body].reshape(3, 3)
        transform[:3, 3] = self.data.xpos[self.base_body]
        return transform

    @property
    def T_world_camera(self) -> np.ndarray:
        return self.T_world_base @ self.T_base_camera

    def state(self) -> RobotState:
        rotation = self.data.xmat[self.base_body].reshape(3, 3)
        qvel = self.data.qvel[self.base_qvel:self.base_qvel + 6]
        return RobotState(self.t_us, self.data.xquat[self.base_body].copy(), rotation.T @ qvel[:3], qvel[3:].copy(),
                          self.data.qpos[self.qpos_idx].copy(), self.data.qvel[self.qvel_idx].copy())

    def pose(self) -> Pose:
        base, camera = self.T_world_base, self.T_world_camera
        return Pose(self.t_us, base[:3, 3], _quat_of_matrix(base[:3, :3]), camera[:3, 3], _quat_of_matrix(camera[:3, :3]))

    def imu(self) -> ImuSample:
        """Camera-frame gyro and specific force (the base's; lever-arm terms are ignored)."""
        rotation_world_camera = self.T_world_camera[:3, :3]
        rotation_base_camera = self.T_base_camera[:3, :3]
        qvel_dot = self.data.qacc[self.base_qvel:self.base_qvel + 3]
        omega_b = self.data.qvel[self.base_qvel + 3:self.base_qvel + 6]
        return ImuSample(self.t_us, rotation_base_camera.T @ omega_b, rotation_world_camera.T @ (qvel_dot - GRAVITY_WORLD))

    def has_fallen(self, min_base_height: float = 0.25) -> bool:
        return bool(self.data.xpos[self.base_body, 2] < min_base_height)
