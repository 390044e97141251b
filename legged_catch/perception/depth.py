"""Monocular 3D position of the ball from its segmented pixels and its known size.

The paper's public code takes Z = f * W_metric / W with W the longer side of the rotated
rectangle. That reads the ball too close in two ways, measured on the simulated throws
(docs/perception.md): off the optical axis a sphere images as an ellipse stretched radially by
1 / cos(angle) (+4 % to +5 % at 20-30 deg, where the balls of a lob pass), and in the first
windows after release the mask holds the ball's sweep, so the long side includes the motion
extent (+10 % to +30 %). The default estimator therefore measures the ball on the view sphere,
in a virtual pinhole camera turned to look at the box centre (where any sphere images as a
circle of diameter f * D / range), and across the motion direction (the box's flow), where the
sweep adds nothing; the centre is then placed at that range along its bearing. The paper's long
side and the short side stay selectable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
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
    min_size_px: float = 16.0  # reference: smaller boxes (beyond ~4 m) are too noisy
    border_px: int = 2  # boxes touching the image border show a cut ball

    def __post_init__(self) -> None:
        if self.size_estimator not in ("across_motion", "long_side", "short_side"):
            raise ValueError(f"size_estimator must be across_motion, long_side or short_side, got {self.size_estimator!r}")
        if not self.min_flow_px >= 0:
            raise ValueError(f"min_flow_px must be >= 0, got {self.min_flow_px}")


def depth_from_size(size_px: float, diameter_m: float, focal_px: float) -> float:
    """Distance of an object of ``diameter_m`` that spans ``size_px`` (along the optical axis of
    the camera the size was measured in)."""
    if size_px <= 0:
        raise ValueError(f"object size in the image must be positive, got {size_px}")
    return focal_px * diameter_m / size_px


def centred_view(pixels: np.ndarray, center: tuple[float, float], camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """Rectified pixels (N, 2) seen by a virtual pinhole camera (focal length f) whose optical axis
    is the bearing of ``center``; returns their virtual pixel coordinates and that unit bearing."""
    x = (np.asarray(pixels, dtype=np.float64)[:, 0] - camera.cx) / camera.fx
    y = (np.asarray(pixels, dtype=np.float64)[:, 1] - camera.cy) / camera.fy
    axis = np.array([(center[0] - camera.cx) / camera.fx, (center[1] - camera.cy) / camera.fy, 1.0])
    axis /= np.linalg.norm(axis)
    right = np.cross((0.0, 1.0, 0.0), axis)  # the axis is never vertical: it lies within the field of view
    right /= np.linalg.norm(right)
    down = np.cross(axis, right)
    rotation = np.stack([right, down, axis])  # rows: virtual camera axes in the camera frame
    rays = np.stack([x, y, np.ones_like(x)], axis=1) @ rotation.T
    return camera.focal_length * rays[:, :2] / rays[:, 2:3], axis


def extent_px(points: np.ndarray, direction: np.ndarray) -> float:
    """Pixel extent of ``points`` (N, 2) along the unit ``direction``, counted edge to edge."""
    along = points @ direction
    return float(along.max() - along.min()) + 1.0


def across_motion_size(box: ObjectBox, camera: CameraModel, min_flow_px: float) -> tuple[float, np.ndarray]:
    """The ball's diameter (px) in the view centred on ``box`` across its flow, and the unit
    bearing of the box centre (camera frame). Without a usable flow: the long side in that view."""
    flow = np.asarray(box.flow, dtype=np.float64)
    speed = float(np.linalg.norm(flow))
    moving = speed >= max(min_flow_px, 1e-9)
    center = np.asarray(box.center, dtype=np.float64)
    ahead = center + (flow / speed if moving else 0.0)  # one pixel along the motion
    view, bearing = centred_view(np.vstack([box.pixels, center, ahead]), box.center, camera)
    points = view[:-2]
    if not moving:
        _, sides, _ = cv2.minAreaRect(points.astype(np.float32))
        return float(max(sides)) + 1.0, bearing
    motion = view[-1] - view[-2]
    across = np.array([-motion[1], motion[0]]) / np.linalg.norm(motion)
    return extent_px(points, across), bearing


def ball_in_camera(box: ObjectBox, camera: CameraModel, diameter_m: float, config: DepthConfig) -> np.ndarray | None:
    """3D ball centre in the camera frame from ``box``, or None when the box is not trustworthy."""
    x0, y0, x1, y1 = box.bounds
    b = config.border_px
    if x0 < b or y0 < b or x1 > camera.width - b or y1 > camera.height - b:
        return None
    if config.size_estimator == "across_motion":
        size_px, bearing = across_motion_size(box, camera, config.min_flow_px)
        if size_px < config.min_size_px:
            return None
        return depth_from_size(size_px, diameter_m, camera.focal_length) * bearing
    size_px = box.short_side if config.size_estimator == "short_side" else box.long_side
    if size_px < config.min_size_px:
        return None
    return camera.backproject(box.center[0], box.center[1], depth_from_size(size_px, diameter_m, camera.focal_length))
