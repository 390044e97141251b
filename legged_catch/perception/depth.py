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
    the camera frame); written out in scalars because the arrays are tiny (a hull's vertices).
    """
    ax, ay = (center[0] - camera.cx) / camera.fx, (center[1] - camera.cy) / camera.fy
    norm = math.sqrt(ax * ax + ay * ay + 1.0)
    ax, ay, az = ax / norm, ay / norm, 1.0 / norm
    horizontal = math.sqrt(ax * ax + az * az)  # > 0: the axis lies within the field of view
    right = (az / horizontal, 0.0, -ax / horizontal)  # (0, 1, 0) x axis, normalised
    down = (ay * right[2], az * right[0] - ax * right[2], -ay * right[0])  # axis x right
    rotation = np.array([right, down, (ax, ay, az)])
    # Normalised rays (x, y, 1) are the homogeneous pixels mapped by K^-1.
    k_inverse = np.array([[1.0 / camera.fx, 0.0, -camera.cx / camera.fx], [0.0, 1.0 / camera.fy, -camera.cy / camera.fy]])
    rays = rotation[:, :2] @ (k_inverse[:, :2] @ np.asarray(pixels, dtype=np.float64).T + k_inverse[:, 2:]) + rotation[:, 2:]
    return (camera.focal_length * rays[:2] / rays[2]).T, rotation


def extent_px(points: np.ndarray, direction: np.ndarray) -> float:
    """Pixel extent of ``points`` (N, 2) along the unit ``direction``, counted edge to edge."""
    along = points @ direction
    return float(along.max() - along.min()) + 1.0


def across_motion_size(box: ObjectBox, camera: CameraModel, min_flow_px: float, centre: str = "box") -> tuple[float, np.ndarray]:
    """The ball's diameter (px) in the view centred on ``box`` across its flow, and the unit
    bearing (camera frame) of the ball centre (``DepthConfig.centre``). Without a usable flow:
    the long side in that view and the box centre."""
    fu, fv = box.flow
    speed = math.hypot(fu, fv)
    moving = speed >= max(min_flow_px, 1e-9)
    step = (fu / speed, fv / speed) if moving else (0.0, 0.0)  # one pixel along the motion
    ends = np.array([box.center, (box.center[0] + step[0], box.center[1] + step[1])])
    # The change of view is a homography, which keeps convex hulls: their vertices hold the extremes.
    view, rotation = centred_view(np.vstack([box.hull, ends]), box.center, camera)
    points = view[:-2]
    if not moving:
        _, sides, _ = cv2.minAreaRect(points.astype(np.float32))
        return float(max(sides)) + 1.0, rotation[2]
    motion = view[-1] - view[-2]
    motion /= math.sqrt(motion @ motion)
    across = np.array([-motion[1], motion[0]])
    size_px = extent_px(points, across)
    if centre == "box":
        return size_px, rotation[2]
    along, sideways = points @ motion, points @ across
    centre_view = motion * (along.max() + 0.5 - 0.5 * size_px) + across * 0.5 * (sideways.max() + sideways.min())
    ray = rotation.T @ np.array([centre_view[0] / camera.focal_length, centre_view[1] / camera.focal_length, 1.0])
    return size_px, ray / math.sqrt(ray @ ray)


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
