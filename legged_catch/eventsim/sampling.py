"""Adaptive sample rate (ESIM): render often enough that nothing moves more than ~1 px between samples.

The static scene's image motion is bounded from the camera's rotation and translation; the
ball's from projecting its extreme points at two nearby instants. The ball's neighbourhood is
re-rendered at its own, usually much higher, rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.eventsim.camera import PixelRays
from legged_catch.eventsim.validation import require_positive

PROBE_STEP = 1e-4  # s between the two poses used to measure image motion


@dataclass(frozen=True)
class SamplingConfig:
    """How far (px) anything may move between two renders, and the interval limits."""

    max_flow_px_per_sample: float = 1.0
    min_interval_s: float = 2e-5
    max_interval_s: float = 4e-3
    ball_margin_px: int = 2

    def __post_init__(self) -> None:
        for name in ("max_flow_px_per_sample", "min_interval_s", "max_interval_s"):
            require_positive(f"sampling {name}", getattr(self, name))
        if self.min_interval_s > self.max_interval_s:
            raise ValueError(f"sampling min_interval_s {self.min_interval_s} exceeds max_interval_s {self.max_interval_s}")
        if not isinstance(self.ball_margin_px, (int, np.integer)) or self.ball_margin_px < 0:
            raise ValueError(f"sampling ball_margin_px must be a non-negative integer, got {self.ball_margin_px!r}")


class SampleIntervals:
    """Next sample interval for the whole image and for the ball's neighbourhood."""

    def __init__(self, config: SamplingConfig, rays: PixelRays):
        self.config = config
        self.rays = rays
        self._focal = max(rays.config.fx, rays.config.fy)

    def _interval(self, flow_px_per_s: float) -> float:
        if flow_px_per_s <= 0:
            return self.config.max_interval_s
        interval = self.config.max_flow_px_per_sample / flow_px_per_s
        return float(np.clip(interval, self.config.min_interval_s, self.config.max_interval_s))

    def background(self, T_now: np.ndarray, T_later: np.ndarray, nearest_depth: float) -> float:
        """Interval from the rotational and translational image motion bound of the static scene.

        A rotation w moves a pixel by at most f w (1 + r^2); a translation v by f v / Z."""
        relative = np.linalg.inv(T_now) @ T_later
        angle = np.arccos(np.clip((np.trace(relative[:3, :3]) - 1) / 2, -1, 1)) / PROBE_STEP
        speed = np.linalg.norm(relative[:3, 3]) / PROBE_STEP
        flow = self._focal * (angle * (1 + self.rays.max_normalized_radius_sq) + speed / max(nearest_depth, 0.05))
        return self._interval(flow)

    def ball(self, points_now_camera: np.ndarray, points_later_camera: np.ndarray, surface_speed: float) -> float:
        """Interval from the image motion of the ball's extreme points (camera frame, (N, 3))
        and the image speed of its spinning texture."""
        depth_now, depth_later = points_now_camera[:, 2], points_later_camera[:, 2]
        in_front = (depth_now > 0.05) & (depth_later > 0.05)
        if not in_front.any():
            return self.config.max_interval_s
        now = points_now_camera[in_front, :2] / depth_now[in_front, None]
        later = points_later_camera[in_front, :2] / depth_later[in_front, None]
        motion = np.linalg.norm(later - now, axis=1).max() / PROBE_STEP
        spin = surface_speed / depth_now[in_front].min()
        return self._interval(self._focal * (motion + spin))
