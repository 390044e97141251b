"""Impact point on the catching plane and the median filter over one throw's estimates.

The plane goes through the base origin and is spanned by gravity and the base y axis, so its
normal ``n = e_y x g`` (base frame) is orthogonal to gravity: along n the parabola is linear in
time and ``t_imp = -(n . p0) / (n . v0)`` is exact (paper Sec. IV-A).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from legged_catch.perception.trajectory import GRAVITY_WORLD_M_S2, Trajectory


def _in_base(trajectory: Trajectory, T_world_base: np.ndarray, gravity_world) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """p0, v0 and gravity in the base frame, and the catching plane's normal ``e_y x g`` there."""
    R_wb, t_wb = T_world_base[:3, :3], T_world_base[:3, 3]
    gravity = R_wb.T @ np.asarray(gravity_world, dtype=float)
    normal = np.array([gravity[2], 0.0, -gravity[0]])  # (0, 1, 0) x g
    return R_wb.T @ (trajectory.p0 - t_wb), R_wb.T @ trajectory.v0, gravity, normal


def _crossing_time(p0: np.ndarray, v0: np.ndarray, normal: np.ndarray) -> float | None:
    """Seconds after t0 at which the base-frame parabola meets the plane; None if it runs parallel."""
    approach = float(normal @ v0)
    if abs(approach) < 1e-9 * max(1.0, math.sqrt(normal @ normal) * math.sqrt(v0 @ v0)):
        return None
    return -float(normal @ p0) / approach


def impact_point(trajectory: Trajectory, T_world_base: np.ndarray, gravity_world=GRAVITY_WORLD_M_S2) -> tuple[np.ndarray, float] | None:
    """Impact point in the base frame and the impact time in seconds after ``trajectory.t0_us``.

    None when the ball moves parallel to the plane (no crossing).
    """
    p0, v0, gravity, normal = _in_base(trajectory, T_world_base, gravity_world)
    t_imp = _crossing_time(p0, v0, normal)
    if t_imp is None:
        return None
    return p0 + v0 * t_imp + 0.5 * gravity * t_imp**2, t_imp


def impact_sigma_m(trajectory: Trajectory, covariance: np.ndarray, T_world_base: np.ndarray, gravity_world=GRAVITY_WORLD_M_S2) -> float | None:
    """Standard deviation (m, root of the covariance's trace) of the impact point of a
    trajectory whose (p0, v0) has the (6, 6) ``covariance``; None without a crossing.

    Linearised with the closed form's Jacobian: with ``t = -(n.p) / (n.v)`` and the impact
    ``x = p + v t + g t^2 / 2``, ``dx = dp + t dv + (v + g t) dt`` and
    ``dt = -(n.dp + t n.dv) / (n.v)`` (base frame; the world's ``dp0, dv0`` turn by R_wb^T)."""
    p0, v0, gravity, normal = _in_base(trajectory, T_world_base, gravity_world)
    t_imp = _crossing_time(p0, v0, normal)
    if t_imp is None:
        return None
    dt_dp = -normal / float(normal @ v0)
    velocity = v0 + gravity * t_imp
    d_position = np.eye(3) + np.outer(velocity, dt_dp)
    R_bw = T_world_base[:3, :3].T
    jacobian = np.hstack([d_position @ R_bw, t_imp * d_position @ R_bw])
    return float(np.sqrt(max(0.0, np.trace(jacobian @ covariance @ jacobian.T))))


class MedianImpactFilter:
    """Component-wise median of the latest ``window`` impact estimates of the current throw."""

    def __init__(self, window: int):
        if window < 1:
            raise ValueError(f"median window must be >= 1, got {window}")
        self._estimates: deque[np.ndarray] = deque(maxlen=window)
        self._median: np.ndarray | None = None  # taken once per push: it is read every update

    def __len__(self) -> int:
        return len(self._estimates)

    def push(self, estimate: np.ndarray) -> np.ndarray:
        """Add one estimate and return the filtered impact point."""
        self._estimates.append(np.asarray(estimate, dtype=float))
        ordered = np.sort(np.stack(self._estimates), axis=0)
        middle = len(ordered) // 2  # np.median's value, without its overhead on a few points
        self._median = ordered[middle] if len(ordered) % 2 else 0.5 * (ordered[middle - 1] + ordered[middle])
        return self.value()

    def value(self) -> np.ndarray | None:
        """Current median, or None before the first estimate."""
        return None if self._median is None else self._median.copy()

    def reset(self) -> None:
        """Forget the throw (a new one has started)."""
        self._estimates.clear()
        self._median = None
