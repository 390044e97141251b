"""The simulated event camera's optics: intrinsics, plumb-bob distortion, mount and pixel rays.

Rays are found by undistorting every pixel centre once (OpenCV), so the renderer casts exactly
the rays the real lens would see. The camera frame is OpenCV's: x right, y down, z forward.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import cv2
import numpy as np

from legged_catch.eventsim.mount import pitched_camera_rotation, robot_camera_mount
from legged_catch.eventsim.validation import require_finite, require_positive, require_shape


@dataclass(frozen=True)
class CameraConfig:
    """DVXplorer at the robot's front; intrinsics from the paper's public calibration (REFERENCE 2)."""

    width: int = 640
    height: int = 480
    fx: float = 593.41
    fy: float = 593.07
    cx: float = 317.64
    cy: float = 228.07
    dist: tuple[float, float, float, float, float] = (-0.4566, 0.5762, -0.0022, -0.0015, 0.0)
    # The mount defaults to the robot MJCF's `event_camera` (pitched up 20 deg, our assumption:
    # balls at net height stay in view longer), so the simulator and the MuJoCo robot agree.
    position_in_base: tuple[float, float, float] = field(default_factory=lambda: robot_camera_mount().position_in_base)
    pitch_up_deg: float = field(default_factory=lambda: robot_camera_mount().pitch_up_deg)

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value <= 0:
                raise ValueError(f"camera {name} must be a positive integer, got {value!r}")
        for name in ("fx", "fy"):
            require_positive(f"camera {name}", getattr(self, name))
        require_finite("camera cx", self.cx)
        require_finite("camera cy", self.cy)
        if not (0 <= self.cx < self.width and 0 <= self.cy < self.height):
            raise ValueError(f"principal point ({self.cx}, {self.cy}) lies outside the {self.width}x{self.height} image")
        require_shape("camera dist (k1, k2, p1, p2, k3)", self.dist, (5,))
        require_shape("camera position_in_base", self.position_in_base, (3,))
        require_finite("camera pitch_up_deg", self.pitch_up_deg)

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def T_base_camera(self) -> np.ndarray:
        """4x4 pose of the camera in the base frame (pitched up about the base y axis)."""
        T = np.eye(4)
        T[:3, :3] = pitched_camera_rotation(self.pitch_up_deg)
        T[:3, 3] = self.position_in_base
        return T


class PixelRays:
    """Undistorted viewing rays of every pixel centre, plus bounds used to cull objects cheaply."""

    def __init__(self, config: CameraConfig):
        self.config = config
        u, v = np.meshgrid(np.arange(config.width, dtype=np.float64), np.arange(config.height, dtype=np.float64))
        pixels = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10)
        normalized = cv2.undistortPoints(pixels, config.matrix, np.asarray(config.dist), R=None, P=None, criteria=criteria)
        normalized = normalized.reshape(config.height, config.width, 2)
        self.x_normalized = normalized[..., 0]
        self.y_normalized = normalized[..., 1]
        self._column_x_range = (self.x_normalized.min(axis=0), self.x_normalized.max(axis=0))
        self._row_y_range = (self.y_normalized.min(axis=1), self.y_normalized.max(axis=1))

    @cached_property
    def directions(self) -> np.ndarray:
        """(3, height, width) float32 unit ray directions in the camera frame, one plane per axis
        (contiguous components keep the renderer's per-axis arithmetic fast)."""
        rays = np.stack([self.x_normalized, self.y_normalized, np.ones_like(self.x_normalized)])
        return np.ascontiguousarray(rays / np.linalg.norm(rays, axis=0), dtype=np.float32)

    @cached_property
    def max_off_axis_angle(self) -> float:
        """Largest angle (rad) between any pixel's ray and the optical axis."""
        return float(np.arccos(self.directions[2].min()))

    def may_see_sphere(self, center_camera: np.ndarray, radius: float) -> bool:
        """False only if a sphere (centre in the camera frame) lies wholly outside the field of view."""
        distance = float(np.linalg.norm(center_camera))
        if distance <= radius:
            return True
        off_axis = np.arccos(np.clip(center_camera[2] / distance, -1, 1))
        return bool(off_axis - np.arcsin(radius / distance) <= self.max_off_axis_angle)

    @cached_property
    def max_normalized_radius_sq(self) -> float:
        """Largest x^2 + y^2 of a ray in normalized coordinates (sets the rotational flow bound)."""
        return float((self.x_normalized**2 + self.y_normalized**2).max())

    def rect_covering(self, x_range: tuple[float, float], y_range: tuple[float, float]) -> tuple[int, int, int, int] | None:
        """Pixel rectangle (u0, v0, u1, v1), end exclusive, holding every pixel whose ray lies in the
        given normalized-coordinate box; None when no pixel does. Conservative under distortion."""
        columns = np.flatnonzero((self._column_x_range[1] >= x_range[0]) & (self._column_x_range[0] <= x_range[1]))
        rows = np.flatnonzero((self._row_y_range[1] >= y_range[0]) & (self._row_y_range[0] <= y_range[1]))
        if columns.size == 0 or rows.size == 0:
            return None
        return int(columns[0]), int(rows[0]), int(columns[-1]) + 1, int(rows[-1]) + 1

    def project(self, points_camera: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) of camera-frame points in front of the camera (lens model included)."""
        points = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
        if np.any(points[:, 2] <= 0):
            raise ValueError("project() needs points in front of the camera (z > 0)")
        pixels, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), self.config.matrix, np.asarray(self.config.dist))
        return pixels.reshape(-1, 2)
