"""Pinhole camera with plumb-bob distortion; events are undistorted through OpenCV once per pixel.

The frontend works in the *rectified* image: the ideal pinhole image with the same intrinsics
``K`` but no distortion. Because event coordinates are integer pixels, the undistorted bearing
of every sensor pixel is computed once with ``cv2.undistortPoints`` and then looked up, which
costs one gather per event instead of an iterative undistortion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np

from legged_catch.perception.dv_calibration import CalibrationError, read_dv_calibration


# Focal length (px) of the paper's 640x480 DVXplorer calibration: pixel thresholds of the
# frontend's configs are given at this focal length and scaled to the camera's (angles).
REFERENCE_FOCAL_PX = 593.24


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics (pixels) and OpenCV distortion ``(k1, k2, p1, p2[, k3[, k4, k5, k6]])``.

    Defaults to nothing: a camera must be given explicitly; :meth:`dvxplorer_reference` returns
    the calibration of the paper's DVXplorer (REFERENCE.md section 2).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple[float, ...] = field(default=(0.0, 0.0, 0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        if int(self.width) <= 0 or int(self.height) <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if not (np.isfinite([self.fx, self.fy, self.cx, self.cy]).all() and self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive and finite, got fx={self.fx}, fy={self.fy}")
        if len(self.dist) not in (4, 5, 8) or not np.all(np.isfinite(self.dist)):
            raise ValueError(f"dist must hold 4, 5 or 8 finite OpenCV coefficients, got {self.dist}")
        object.__setattr__(self, "dist", tuple(float(d) for d in self.dist))

    @classmethod
    def dvxplorer_reference(cls) -> "CameraModel":
        """The 640x480 DVXplorer calibration used by the paper's public code."""
        return cls(640, 480, 593.41, 593.07, 317.64, 228.07, (-0.4566, 0.5762, -0.0022, -0.0015, 0.0))

    @classmethod
    def from_dv_calibration(cls, path: str | Path, camera_name: str | None = None) -> "CameraModel":
        """The camera of a DV calibration file (``camera_name``, or the file's only camera).

        DV's ``radialTangential`` model is OpenCV's plumb bob; an ``equidistant`` (fisheye)
        calibration is refused, since the frontend's lookup undistorts with the plumb bob.
        """
        calibration = read_dv_calibration(path, camera_name)
        if calibration.distortion_model not in ("radialTangential", "none"):
            raise CalibrationError(f"{path}: camera {calibration.name!r} uses the {calibration.distortion_model!r} "
                                   "distortion model; CameraModel supports radialTangential (OpenCV plumb bob) only")
        dist = calibration.distortion if calibration.distortion_model == "radialTangential" else (0.0,) * 5
        return cls(calibration.width, calibration.height, *calibration.focal_length, *calibration.principal_point,
                   dist=dist)

    @property
    def K(self) -> np.ndarray:
        """3x3 calibration matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def focal_length(self) -> float:
        """Mean focal length in pixels (used for depth from size)."""
        return 0.5 * (self.fx + self.fy)

    @classmethod
    def pinhole(cls, width: int, height: int, horizontal_fov_deg: float) -> "CameraModel":
        """An undistorted camera of the given horizontal field of view, principal point centred."""
        if not 0.0 < horizontal_fov_deg < 180.0:
            raise ValueError(f"horizontal_fov_deg must be in (0, 180), got {horizontal_fov_deg}")
        focal = 0.5 * width / np.tan(np.radians(0.5 * horizontal_fov_deg))
        return cls(width, height, focal, focal, 0.5 * width, 0.5 * height)

    def pixels_per_reference_pixel(self, reference_focal_px: float = REFERENCE_FOCAL_PX) -> float:
        """How many of this camera's pixels span the angle of one pixel at ``reference_focal_px``."""
        return self.focal_length / reference_focal_px

    def undistort_points(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Normalised undistorted coordinates (N, 2) of distorted pixel coordinates."""
        pixels = np.stack([np.asarray(u, float), np.asarray(v, float)], axis=-1).reshape(-1, 1, 2)
        return cv2.undistortPoints(pixels, self.K, np.asarray(self.dist)).reshape(-1, 2)

    @cached_property
    def normalised_lookup(self) -> np.ndarray:
        """(height * width, 2) float32 normalised undistorted bearing of each pixel, row-major."""
        v, u = np.mgrid[0 : self.height, 0 : self.width]
        return self.undistort_points(u.ravel(), v.ravel()).astype(np.float32)

    def distort_normalised(self, xy: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates (N, 2) of normalised undistorted coordinates (N, 2)."""
        points = np.column_stack([np.asarray(xy, float).reshape(-1, 2), np.ones(len(xy))])
        pixels, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), self.K, np.asarray(self.dist))
        return pixels.reshape(-1, 2)

    def distort_point(self, x: float, y: float) -> tuple[float, float]:
        """:meth:`distort_normalised` of one point, in scalars (OpenCV's model written out: once per detection,
        where ``cv2.projectPoints`` and its arrays cost tens of microseconds)."""
        k1, k2, p1, p2, k3, k4, k5, k6 = (*self.dist, 0.0, 0.0, 0.0, 0.0)[:8] if len(self.dist) < 8 else self.dist
        r2 = x * x + y * y
        radial = (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return self.fx * xd + self.cx, self.fy * yd + self.cy

    def backproject(self, u: float, v: float, depth: float) -> np.ndarray:
        """3D point (camera frame, metres) at ``depth`` along the ray of rectified pixel (u, v)."""
        return depth * np.array([(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0])
