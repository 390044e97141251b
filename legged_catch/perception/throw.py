"""The detections of the current throw, and when a new throw begins.

A throw ends after a few consecutive updates without a ball detection (reference: 5); the next
detection then starts a new throw, so the RANSAC set and the median filter never mix two
throws, unless it lies on the current throw's fitted path: the robot's own lunge can hide the
ball for tens of milliseconds, and a restart then throws away the detections the estimate needs
most. Until then the last throw's estimate stays valid: the ball leaves the field of view
before it reaches the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np


@dataclass(frozen=True)
class ThrowConfig:
    """Throw segmentation and history sizes (reference values, except the median window).

    The median runs over the latest published impacts, and each later fit sees a superset of
    the earlier fits' detections: a long window keeps the early, worse estimates. Three still
    outvote one bad RANSAC draw; on the 80 simulated throws of docs/eventsim.md, 3 instead of
    15 raised the Table II cells from 75/80/75/90 % to 80/85/85/90 % (gated fits in both).
    """

    reset_after_missed: int = 5
    # After such a gap a detection continues the throw (None: every gap ends it, the reference rule) when it
    # lies within this distance of the current throw's fitted path (at its time) across the camera's line of
    # sight, and its range within ``resume_range_fraction`` of the path's. The closed loop's lunges hid the
    # ball for 50-100 ms (docs/experiments/closed_loop.md); the path's drift over that is centimetres. The
    # two are judged apart because a size-based range can be tens of per cent off while the bearing is
    # good to a pixel: a 3D distance split slow lobs whose returning ball read 16 % far (0.5 m at 3.3 m), and
    # the first window after a gap holds a fragment of the ball (33 % far on the synthetic test throw).
    # Another ball on the same line of sight (a new throw from the thrower) is metres farther.
    resume_within_m: float | None = 0.3
    resume_range_fraction: float = 0.5
    max_points: int = 50
    # 4: fewer detections first fit a few ms sooner and no better (docs/experiments/perception.md).
    min_points_for_fit: int = 4
    median_window: int = 3

    def __post_init__(self) -> None:
        if self.reset_after_missed < 1:
            raise ValueError(f"reset_after_missed must be >= 1, got {self.reset_after_missed}")
        if not 2 <= self.min_points_for_fit <= self.max_points:
            raise ValueError(f"min_points_for_fit must be in [2, max_points={self.max_points}] (a parabola needs two points), got {self.min_points_for_fit}")
        if self.median_window < 1:
            raise ValueError(f"median_window must be >= 1, got {self.median_window}")
        if self.resume_within_m is not None and not self.resume_within_m > 0:
            raise ValueError(f"resume_within_m must be positive or None, got {self.resume_within_m}")
        if not 0 < self.resume_range_fraction < 1:
            raise ValueError(f"resume_range_fraction must be in (0, 1), got {self.resume_range_fraction}")


class Detections(NamedTuple):
    """One throw's detections: (N,) times (us), (N, 3) world points, the (N, 3, 3) rotations
    and (N, 3) centres of the cameras that saw them (world frame), and (N,) each range's own
    relative noise (NaN: unknown)."""

    t_us: np.ndarray
    points: np.ndarray
    rotations: np.ndarray
    camera_positions: np.ndarray
    range_sigma: np.ndarray


class ThrowTrack:
    """Detections (time, world point, camera pose) of one throw, the latest ``max_points``.

    Kept in arrays of twice that length, appended at the end and moved to the front of new
    arrays when full, so that :meth:`arrays` (every update) hands out views instead of stacking
    a deque per field (4 copies, 0.03-0.09 ms). No entry of a view is written again."""

    def __init__(self, config: ThrowConfig) -> None:
        self._config = config
        self._missed = 0
        self._start = self._stop = 0  # the current throw's entries
        self._storage = self._new_storage()

    def _new_storage(self) -> Detections:
        capacity = 2 * self._config.max_points
        return Detections(np.zeros(capacity, dtype=np.int64), np.zeros((capacity, 3)), np.zeros((capacity, 3, 3)), np.zeros((capacity, 3)),
                          np.full(capacity, np.nan))

    def __len__(self) -> int:
        return self._stop - self._start

    def record(self, t_us: int, point_world: np.ndarray | None, T_world_camera: np.ndarray,
               predict: Callable[[int], np.ndarray | None] | None = None, range_sigma: float = math.nan) -> bool:
        """Add this update's detection (None = missed) seen from the camera pose ``T_world_camera``
        (4x4), its range's relative noise ``range_sigma`` (NaN: unknown); True when it starts a new throw.
        ``predict(t_us)``: where the current throw's fitted path puts the ball (None: no fit yet); asked
        only for a detection after a gap."""
        if point_world is None:
            self._missed += 1
            return False
        T_world_camera = np.asarray(T_world_camera, dtype=float)
        new_throw = not len(self) or (self._missed >= self._config.reset_after_missed
                                      and not self._on_path(t_us, point_world, T_world_camera[:3, 3], predict))
        if new_throw:
            self.clear()
        self._missed = 0
        self._append(int(t_us), point_world, T_world_camera, range_sigma)
        return new_throw

    def _append(self, t_us: int, point_world: np.ndarray, pose: np.ndarray, range_sigma: float) -> None:
        """Write one detection after the current ones (moving them into new arrays when full)."""
        if self._stop == self._storage.t_us.size:
            kept = slice(self._start, self._stop)
            old, self._storage = self._storage, self._new_storage()
            for new_field, old_field in zip(self._storage, old):
                new_field[: self._stop - self._start] = old_field[kept]
            self._start, self._stop = 0, self._stop - self._start
        t, points, rotations, positions, sigmas = self._storage
        t[self._stop], points[self._stop], rotations[self._stop], positions[self._stop] = t_us, point_world, pose[:3, :3], pose[:3, 3]
        sigmas[self._stop] = range_sigma
        self._stop += 1
        self._start = max(self._start, self._stop - self._config.max_points)

    def _on_path(self, t_us: int, point_world: np.ndarray, camera_position: np.ndarray,
                 predict: Callable[[int], np.ndarray | None] | None) -> bool:
        """Whether a detection after a gap, seen from ``camera_position``, lies on the fitted path: within
        ``resume_within_m`` of it across the line of sight and ``resume_range_fraction`` along it."""
        config = self._config
        if predict is None or config.resume_within_m is None:
            return False
        predicted = predict(t_us)
        if predicted is None:
            return False
        seen, expected = np.asarray(point_world, dtype=float) - camera_position, predicted - camera_position
        seen_range, expected_range = float(np.linalg.norm(seen)), float(np.linalg.norm(expected))
        if not (seen_range > 0 and expected_range > 0 and abs(seen_range / expected_range - 1.0) < config.resume_range_fraction):
            return False
        return float(np.linalg.norm(np.cross(seen / seen_range, expected))) < config.resume_within_m

    @property
    def ended(self) -> bool:
        """The ball has been missed long enough that a detection now starts a new throw unless it lies
        on the current one's path."""
        return self._missed >= self._config.reset_after_missed

    @property
    def ready(self) -> bool:
        """Enough detections for a trajectory fit."""
        return len(self) >= self._config.min_points_for_fit

    def arrays(self) -> Detections:
        """The detections as arrays: views of the track's storage, which it never writes again
        (read them, do not write to them)."""
        kept = slice(self._start, self._stop)
        return Detections(*(field[kept] for field in self._storage))

    def clear(self) -> None:
        self._storage = self._new_storage()  # the views handed out keep the old arrays
        self._start = self._stop = 0
        self._missed = 0
