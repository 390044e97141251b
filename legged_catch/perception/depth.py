"""Monocular 3D position of the ball from its segmented pixels and its known size.

The paper's public code takes Z = f * W_metric / W with W the longer side of the rotated
rectangle. That reads the ball too close in two ways, measured on the simulated throws
(docs/experiments/perception.md): off the optical axis a sphere images as an ellipse stretched radially by
1 / cos(angle) (the long side read +4 % to +5 % at 20-30 deg, where the balls of a lob pass),
and in the first windows after release the mask holds the ball's sweep, so the long side
includes the motion extent (+8 % to +29 % on one lob). The default estimator therefore measures the ball on the view sphere,
in a virtual pinhole camera turned to look at the box centre (where any sphere images as a
circle of diameter f * D / range), and across the motion direction (the box's flow), where the
sweep adds nothing; the centre is then placed at that range along its bearing, taken half a
diameter behind the mask's leading edge (the newest events), where the box centre trails the
ball's sweep or leads its newest crescent. The paper's long side, the short side and the box
centre stay selectable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import cv2
import numba
import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.clustering import ObjectBox


@dataclass(frozen=True)
class DepthConfig:
    """How the ball's image size is measured, and which boxes are trusted."""

    # "across_motion": extent across the flow on the view sphere (range along the bearing);
    # "long_side": the paper's (Z along the optical axis); "short_side": the crescent's width.
    size_estimator: Literal["across_motion", "long_side", "short_side"] = "across_motion"
    min_flow_px: float = 0.5  # slower boxes have no reliable motion direction: long side on the view sphere
    # Where the ball's centre is taken (across_motion only). "box": the box centre (paper). The
    # newest events lie on the ball's leading edge, while the mask holds the sweep (early) or the
    # newest crescent (later): the box centre trails or leads the ball along the motion (measured:
    # 3 px ahead, median). "leading_edge": half the measured diameter behind the leading edge,
    # midway across the motion.
    centre: Literal["box", "leading_edge"] = "leading_edge"
    # Smaller boxes are too noisy. Reference code: 16 px (the ball at 3.7 m with its lens); 12 px
    # (4.9 m) lets the early gate (acceptance.py) publish fast throws sooner (docs/experiments/perception.md).
    min_size_px: float = 12.0
    border_px: float = 2.0  # boxes touching the image border show a cut ball

    def scaled(self, pixels_per_pixel: float) -> "DepthConfig":
        """The pixel thresholds for a camera with ``pixels_per_pixel`` of its pixels per one of these."""
        return replace(self, min_flow_px=self.min_flow_px * pixels_per_pixel, min_size_px=self.min_size_px * pixels_per_pixel,
                       border_px=self.border_px * pixels_per_pixel)

    def __post_init__(self) -> None:
        if self.size_estimator not in ("across_motion", "long_side", "short_side"):
            raise ValueError(f"size_estimator must be across_motion, long_side or short_side, got {self.size_estimator!r}")
        if not self.min_flow_px >= 0:
            raise ValueError(f"min_flow_px must be >= 0, got {self.min_flow_px}")
        if self.centre not in ("box", "leading_edge"):
            raise ValueError(f"centre must be box or leading_edge, got {self.centre!r}")


def depth_from_size(size_px: float, diameter_m: float, focal_px: float) -> float:
    """Distance of an object of ``diameter_m`` that spans ``size_px`` (along the optical axis of
    the camera the size was measured in)."""
    if size_px <= 0:
        raise ValueError(f"object size in the image must be positive, got {size_px}")
    return focal_px * diameter_m / size_px


def centred_view(pixels: np.ndarray, center: tuple[float, float], camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """Rectified pixels (N, 2) seen by a virtual pinhole camera (focal length f) whose optical axis
    is the bearing of ``center``; returns their virtual pixel coordinates and the virtual camera's
    rotation (rows: its axes in the camera frame; the last row is that unit bearing).

    The virtual camera keeps the real one's y axis in its y-z plane (its x axis is horizontal in
    the camera frame).
    """
    pixels = np.ascontiguousarray(pixels, dtype=np.float64).reshape(-1, 2)
    view, rotation = np.empty_like(pixels), np.empty((3, 3))
    _centred_view(pixels, center[0], center[1], camera.fx, camera.fy, camera.cx, camera.cy, camera.focal_length, view, rotation)
    return view, rotation


# Compiled (or loaded from numba's cache) at import, as the across-motion size below: the arrays
# are a hull's few dozen vertices, and in numpy the view and the extents were about 30 small-array
# calls per box (0.1 ms per update at 2 Mev/s, stage timers).
@numba.njit("void(f8, f8, f8[:, ::1])", cache=True, nogil=True)
def view_rotation(ax: float, ay: float, rotation: np.ndarray) -> None:
    """Into ``rotation`` (3, 3; rows: its axes in the camera frame) the virtual camera of
    :func:`centred_view` whose optical axis is the normalised ray (ax, ay, 1)."""
    norm = np.sqrt(ax * ax + ay * ay + 1.0)
    ax, ay, az = ax / norm, ay / norm, 1.0 / norm
    horizontal = np.sqrt(ax * ax + az * az)  # > 0: the axis lies within the field of view
    rotation[0, 0], rotation[0, 1], rotation[0, 2] = az / horizontal, 0.0, -ax / horizontal  # (0, 1, 0) x axis, normalised
    rotation[1, 0] = ay * rotation[0, 2]  # axis x right
    rotation[1, 1] = az * rotation[0, 0] - ax * rotation[0, 2]
    rotation[1, 2] = -ay * rotation[0, 0]
    rotation[2, 0], rotation[2, 1], rotation[2, 2] = ax, ay, az


@numba.njit("void(f8[:, ::1], f8, f8, f8, f8, f8, f8, f8, f8[:, ::1], f8[:, ::1])", cache=True, nogil=True)
def _centred_view(pixels, center_x, center_y, fx, fy, cx, cy, focal, view, rotation) -> None:
    """:func:`centred_view` into ``view`` (N, 2) and ``rotation`` (3, 3)."""
    view_rotation((center_x - cx) / fx, (center_y - cy) / fy, rotation)
    for i in range(pixels.shape[0]):
        x, y = (pixels[i, 0] - cx) / fx, (pixels[i, 1] - cy) / fy  # the normalised ray (x, y, 1)
        rx = rotation[0, 0] * x + rotation[0, 1] * y + rotation[0, 2]
        ry = rotation[1, 0] * x + rotation[1, 1] * y + rotation[1, 2]
        rz = rotation[2, 0] * x + rotation[2, 1] * y + rotation[2, 2]
        view[i, 0], view[i, 1] = focal * rx / rz, focal * ry / rz


@numba.njit("f8(f8[:, ::1], f8, f8, f8, f8, f8, f8, f8, f8, f8, b1, f8[::1])", cache=True, nogil=True)
def _across_motion(hull, center_x, center_y, step_x, step_y, fx, fy, cx, cy, focal, leading_edge, bearing) -> float:
    """The size and (into ``bearing``) the unit bearing of :func:`across_motion_size` for a
    moving box: ``hull`` (N, 2) its hull, (step_x, step_y) one pixel along its flow."""
    n = hull.shape[0]
    points = np.empty((n + 2, 2))
    points[:n] = hull
    points[n, 0], points[n, 1], points[n + 1, 0], points[n + 1, 1] = center_x, center_y, center_x + step_x, center_y + step_y
    view, rotation = np.empty_like(points), np.empty((3, 3))
    _centred_view(points, center_x, center_y, fx, fy, cx, cy, focal, view, rotation)
    motion_x, motion_y = view[n + 1, 0] - view[n, 0], view[n + 1, 1] - view[n, 1]
    length = np.sqrt(motion_x * motion_x + motion_y * motion_y)
    motion_x, motion_y = motion_x / length, motion_y / length
    across_x, across_y = -motion_y, motion_x
    along_max, sideways_min, sideways_max = -np.inf, np.inf, -np.inf
    for i in range(n):
        along = view[i, 0] * motion_x + view[i, 1] * motion_y
        sideways = view[i, 0] * across_x + view[i, 1] * across_y
        along_max, sideways_min, sideways_max = max(along_max, along), min(sideways_min, sideways), max(sideways_max, sideways)
    size_px = sideways_max - sideways_min + 1.0  # edge to edge
    if not leading_edge:
        bearing[:] = rotation[2]
        return size_px
    # Half the measured diameter behind the leading edge, midway across the motion.
    forward, sideways = along_max + 0.5 - 0.5 * size_px, 0.5 * (sideways_max + sideways_min)
    ray_x, ray_y = (motion_x * forward + across_x * sideways) / focal, (motion_y * forward + across_y * sideways) / focal
    for a in range(3):
        bearing[a] = rotation[0, a] * ray_x + rotation[1, a] * ray_y + rotation[2, a]
    norm = np.sqrt(bearing[0] * bearing[0] + bearing[1] * bearing[1] + bearing[2] * bearing[2])
    for a in range(3):
        bearing[a] /= norm
    return size_px


def across_motion_size(box: ObjectBox, camera: CameraModel, min_flow_px: float, centre: str = "box") -> tuple[float, np.ndarray]:
    """The ball's diameter (px) in the view centred on ``box`` across its flow, and the unit
    bearing (camera frame) of the ball centre (``DepthConfig.centre``). Without a usable flow:
    the long side in that view and the box centre."""
    fu, fv = box.flow
    speed = math.hypot(fu, fv)
    # The change of view is a homography, which keeps convex hulls: their vertices hold the extremes.
    if speed < max(min_flow_px, 1e-9):
        view, rotation = centred_view(box.hull, box.center, camera)
        _, sides, _ = cv2.minAreaRect(view.astype(np.float32))
        return float(max(sides)) + 1.0, rotation[2]
    bearing = np.empty(3)
    size_px = _across_motion(np.ascontiguousarray(box.hull, dtype=np.float64), box.center[0], box.center[1], fu / speed, fv / speed,
                             camera.fx, camera.fy, camera.cx, camera.cy, camera.focal_length, centre == "leading_edge", bearing)
    return size_px, bearing


def ball_in_camera(box: ObjectBox, camera: CameraModel, diameter_m: float, config: DepthConfig) -> np.ndarray | None:
    """3D ball centre in the camera frame from ``box``, or None when the box is not trustworthy."""
    x0, y0, x1, y1 = box.bounds
    b = config.border_px
    if x0 < b or y0 < b or x1 > camera.width - b or y1 > camera.height - b:
        return None
    if config.size_estimator == "across_motion":
        size_px, bearing = across_motion_size(box, camera, config.min_flow_px, config.centre)
        if size_px < config.min_size_px:
            return None
        return depth_from_size(size_px, diameter_m, camera.focal_length) * bearing
    size_px = box.short_side if config.size_estimator == "short_side" else box.long_side
    if size_px < config.min_size_px:
        return None
    return camera.backproject(box.center[0], box.center[1], depth_from_size(size_px, diameter_m, camera.focal_length))
