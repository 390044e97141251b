"""Which of the update's boxes is the ball: the one nearest where the throw says it is, else the largest.

The reference pipeline takes the largest box. While the robot lunges, its camera's translation (which the
gyro compensation cannot remove) turns the background's edges into moving blobs larger than the ball: on
the catcher's own lunges the ball was another box than the largest in 105 of 1063 updates with the ball in
view (docs/experiments/perception.md, session 19), and the largest box then either failed the depth gates
(no detection) or entered the throw as a wrong point. Once a throw is under way its published path, or
its last detection, says where the ball should be; the boxes near that are tried first, nearest first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.clustering import ObjectBox
from legged_catch.perception.depth import DepthConfig, ball_in_camera


@dataclass(frozen=True)
class BallChoiceConfig:
    """How far from the predicted ball a box may lie and still be preferred to the largest."""

    enabled: bool = True
    # Radius of the preference, in predicted ball diameters: the ball moves a few pixels per update early
    # and up to about a diameter late (near the robot), and a fit 0.3 m off at 4 m is about 3 diameters away.
    gate_diameters: float = 3.0
    min_gate_px: float = 20.0  # the radius's floor (scaled with the camera, see FrontendConfig)

    def scaled(self, pixels_per_pixel: float) -> "BallChoiceConfig":
        """The pixel floor for a camera with ``pixels_per_pixel`` of its pixels per one of these."""
        return replace(self, min_gate_px=self.min_gate_px * pixels_per_pixel)

    def __post_init__(self) -> None:
        for name in ("gate_diameters", "min_gate_px"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")


def choose_ball(boxes: list[ObjectBox], predicted_camera: np.ndarray | None, camera: CameraModel, diameter_m: float,
                depth: DepthConfig, config: BallChoiceConfig) -> np.ndarray | None:
    """The ball's centre (camera frame) from ``boxes`` (largest first), or None.

    ``predicted_camera``: where the current throw puts the ball now, in the camera frame (None: no
    throw under way). The boxes whose centre lies within the gate of its image are tried nearest
    first, and the first that passes the depth gates is the ball; if none does (or there is no
    prediction), the largest box is, as in the reference pipeline.
    """
    if not boxes:
        return None
    if config.enabled and predicted_camera is not None and predicted_camera[2] > 0:
        predicted_range = float(np.linalg.norm(predicted_camera))
        u = camera.fx * predicted_camera[0] / predicted_camera[2] + camera.cx
        v = camera.fy * predicted_camera[1] / predicted_camera[2] + camera.cy
        gate = max(config.gate_diameters * camera.focal_length * diameter_m / predicted_range, config.min_gate_px)
        distances = [math.hypot(box.center[0] - u, box.center[1] - v) for box in boxes]
        for index in sorted(range(len(boxes)), key=distances.__getitem__):
            if distances[index] > gate:
                break
            point = ball_in_camera(boxes[index], camera, diameter_m, depth)
            if point is not None:
                return point
            if index == 0:  # the largest box, the fallback below, has just failed the depth gates
                return None
    return ball_in_camera(boxes[0], camera, diameter_m, depth)
