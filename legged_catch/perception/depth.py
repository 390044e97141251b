"""Monocular 3D position of the ball from its box and its known size: Z = f * W_metric / W.

The paper's public code measures W on the longer side of the rotated rectangle; that is the
default here too. The shorter side is the choice for slow balls whose segmented region is only
a crescent of the disc; which side to use is a config field.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.clustering import ObjectBox


@dataclass(frozen=True)
class DepthConfig:
    """Which box side gives the ball's image size, and which boxes are trusted."""

    size_side: Literal["short", "long"] = "long"
    min_size_px: float = 16.0  # reference: smaller boxes (beyond ~4 m) are too noisy
    border_px: int = 2  # boxes touching the image border show a cut ball


def depth_from_size(size_px: float, diameter_m: float, focal_px: float) -> float:
    """Depth along the optical axis of an object of ``diameter_m`` that spans ``size_px``."""
    if size_px <= 0:
        raise ValueError(f"object size in the image must be positive, got {size_px}")
    return focal_px * diameter_m / size_px


def ball_in_camera(box: ObjectBox, camera: CameraModel, diameter_m: float, config: DepthConfig) -> np.ndarray | None:
    """3D ball centre in the camera frame from ``box``, or None when the box is not trustworthy."""
    size_px = box.short_side if config.size_side == "short" else box.long_side
    if size_px < config.min_size_px:
        return None
    x0, y0, x1, y1 = box.bounds
    b = config.border_px
    if x0 < b or y0 < b or x1 > camera.width - b or y1 > camera.height - b:
        return None
    depth = depth_from_size(size_px, diameter_m, camera.focal_length)
    return camera.backproject(box.center[0], box.center[1], depth)
