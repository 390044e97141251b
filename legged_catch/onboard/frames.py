"""Rigid transforms from the wire's (position, w-x-y-z quaternion) pairs."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

GRAVITY_DIRECTION_WORLD = np.array([0.0, 0.0, -1.0])


def rotation_matrix(quat_wxyz: np.ndarray) -> np.ndarray:
    """3x3 rotation of a unit quaternion (w, x, y, z); raises ValueError if it is far from unit."""
    quat = np.asarray(quat_wxyz, dtype=np.float64)
    norm = np.linalg.norm(quat)
    if not abs(norm - 1.0) < 1e-2:
        raise ValueError(f"quaternion norm is {norm:.4f}, expected 1")
    return Rotation.from_quat(quat / norm, scalar_first=True).as_matrix()


def pose_matrix(pos: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform T_world_frame."""
    transform = np.eye(4)
    transform[:3, :3] = rotation_matrix(quat_wxyz)
    transform[:3, 3] = pos
    return transform


def to_frame(transform_world_frame: np.ndarray, point_world: np.ndarray) -> np.ndarray:
    """A world point expressed in the frame."""
    rot, pos = transform_world_frame[:3, :3], transform_world_frame[:3, 3]
    return rot.T @ (np.asarray(point_world) - pos)


def to_world(transform_world_frame: np.ndarray, point_frame: np.ndarray) -> np.ndarray:
    return transform_world_frame[:3, :3] @ np.asarray(point_frame) + transform_world_frame[:3, 3]


def projected_gravity(quat_world_base: np.ndarray) -> np.ndarray:
    """Unit gravity direction in the base frame (legged_gym's projected_gravity)."""
    return rotation_matrix(quat_world_base).T @ GRAVITY_DIRECTION_WORLD
