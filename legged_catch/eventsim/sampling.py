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
    # The static scene's full frames may let it move this far instead (None: max_flow_px_per_sample). A robot
    # that lunges turns its camera at 1-3 rad/s: at 1 px a full frame every 0.2-0.5 ms; the ball's box keeps its
    # own rate, which includes the camera's motion.
    max_background_flow_px_per_sample: float | None = None
    # None, or a full frame also at every multiple of this period: a live camera told its pose at those times
    # (each physics step) can then hand on every event up to each of them (live_camera.py).
    full_frame_grid_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("max_flow_px_per_sample", "min_interval_s", "max_interval_s"):
            require_positive(f"sampling {name}", getattr(self, name))
        if self.max_background_flow_px_per_sample is not None:
            require_positive("sampling max_background_flow_px_per_sample", self.max_background_flow_px_per_sample)
        if self.full_frame_grid_s is not None:
            require_positive("sampling full_frame_grid_s", self.full_frame_grid_s)
        if self.min_interval_s > self.max_interval_s:
            raise ValueError(f"sampling min_interval_s {self.min_interval_s} exceeds max_interval_s {self.max_interval_s}")
        if not isinstance(self.ball_margin_px, (int, np.integer)) or self.ball_margin_px < 0:
            raise ValueError(f"sampling ball_margin_px must be a non-negative integer, got {self.ball_margin_px!r}")


def grid_time(time: float, grid_s: float) -> float:
    """``time`` as the grid point it lies within a microsecond of (the same float every caller gets), else as is."""
    index = round(time / grid_s)
    return index * grid_s if abs(time - index * grid_s) < 1e-6 else time


def next_grid_time(time: float, grid_s: float) -> float:
    """The first grid point after ``time`` (a time within a microsecond of a grid point counts as on it)."""
    return (int(np.floor(time / grid_s + 1e-6)) + 1) * grid_s


class SampleIntervals:
    """Next sample interval for the whole image and for the ball's neighbourhood."""

    def __init__(self, config: SamplingConfig, rays: PixelRays):
        self.config = config
        self.rays = rays
        self._focal = max(rays.config.fx, rays.config.fy)

    def _interval(self, flow_px_per_s: float, max_flow_px: float) -> float:
        if flow_px_per_s <= 0:
            return self.config.max_interval_s
        interval = max_flow_px / flow_px_per_s
        return float(np.clip(interval, self.config.min_interval_s, self.config.max_interval_s))

    def background(self, T_now: np.ndarray, T_later: np.ndarray, nearest_depth: float) -> float:
        """Interval from the rotational and translational image motion bound of the static scene.

        A rotation w moves a pixel by at most f w (1 + r^2); a translation v by f v / Z."""
        relative = np.linalg.inv(T_now) @ T_later
        angle = np.arccos(np.clip((np.trace(relative[:3, :3]) - 1) / 2, -1, 1)) / PROBE_STEP
        speed = np.linalg.norm(relative[:3, 3]) / PROBE_STEP
        flow = self._focal * (angle * (1 + self.rays.max_normalized_radius_sq) + speed / max(nearest_depth, 0.05))
        background = self.config.max_background_flow_px_per_sample
        return self._interval(flow, self.config.max_flow_px_per_sample if background is None else background)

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
        return self._interval(self._focal * (motion + spin), self.config.max_flow_px_per_sample)
