"""Impact point on the catching plane and the median filter over one throw's estimates.

The plane goes through the base origin and is spanned by gravity and the base y axis, so its
normal ``n = e_y x g`` (base frame) is orthogonal to gravity: along n the parabola is linear in
time and ``t_imp = -(n . p0) / (n . v0)`` is exact (paper Sec. IV-A).
"""

from __future__ import annotations

import math
from collections import deque

import numba
import numpy as np

from legged_catch.perception.trajectory import GRAVITY_WORLD_M_S2, Trajectory


def impact_point(trajectory: Trajectory, T_world_base: np.ndarray, gravity_world=GRAVITY_WORLD_M_S2) -> tuple[np.ndarray, float] | None:
    """Impact point in the base frame and the impact time in seconds after ``trajectory.t0_us``.

    None when the ball moves parallel to the plane (no crossing).
    """
    out = np.empty(5)
    if not _impact(*_kernel_inputs(trajectory, T_world_base, gravity_world), _NO_COVARIANCE, out):
        return None
    return out[:3], float(out[3])


def impact_sigma_m(trajectory: Trajectory, covariance: np.ndarray, T_world_base: np.ndarray, gravity_world=GRAVITY_WORLD_M_S2) -> float | None:
    """Standard deviation (m, root of the covariance's trace) of the impact point of a
    trajectory whose (p0, v0) has the (6, 6) ``covariance``; None without a crossing.

    Linearised with the closed form's Jacobian: with ``t = -(n.p) / (n.v)`` and the impact
    ``x = p + v t + g t^2 / 2``, ``dx = dp + t dv + (v + g t) dt`` and
    ``dt = -(n.dp + t n.dv) / (n.v)`` (base frame; the world's ``dp0, dv0`` turn by R_wb^T)."""
    covariance = np.asarray(covariance, dtype=float)
    if covariance.shape != (6, 6):
        raise ValueError(f"covariance must be (6, 6), got {covariance.shape}")
    out = np.empty(5)
    return float(out[4]) if _impact(*_kernel_inputs(trajectory, T_world_base, gravity_world), covariance, out) else None


_NO_COVARIANCE = np.zeros((0, 0))


def _kernel_inputs(trajectory: Trajectory, T_world_base: np.ndarray, gravity_world) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """p0, v0, the base pose and gravity as the kernel takes them (float64 arrays)."""
    return (np.asarray(trajectory.p0, dtype=float).reshape(3), np.asarray(trajectory.v0, dtype=float).reshape(3),
            np.asarray(T_world_base, dtype=float), np.asarray(gravity_world, dtype=float).reshape(3))


# Compiled (or loaded from numba's cache) at import: in numpy the base-frame vectors, the crossing
# and the Jacobian were about 25 small-array calls (in the frontend 0.035 ms per impact point and
# 0.09 ms per sigma, stage timers at 2 Mev/s; compiled 4-5 us a call, most of it the call itself).
@numba.njit("b1(f8[:], f8[:], f8[:, :], f8[:], f8[:, :], f8[::1])", cache=True, nogil=True)
def _impact(p0_world: np.ndarray, v0_world: np.ndarray, T_world_base: np.ndarray, gravity_world: np.ndarray, covariance: np.ndarray,
            out: np.ndarray) -> bool:
    """Whether the parabola crosses the plane; if so, writes the base frame's impact point into
    ``out[:3]``, its time after t0 into ``out[3]`` and, for a (6, 6) ``covariance`` (else
    (0, 0)), the impact's standard deviation into ``out[4]``."""
    p, v, g = np.empty(3), np.empty(3), np.empty(3)
    for a in range(3):  # R_wb^T (world vector); p0 relative to the base origin
        p[a] = v[a] = g[a] = 0.0
        for k in range(3):
            p[a] += T_world_base[k, a] * (p0_world[k] - T_world_base[k, 3])
            v[a] += T_world_base[k, a] * v0_world[k]
            g[a] += T_world_base[k, a] * gravity_world[k]
    normal = (g[2], 0.0, -g[0])  # (0, 1, 0) x g
    approach = normal[0] * v[0] + normal[2] * v[2]
    normal_length = math.sqrt(normal[0] * normal[0] + normal[2] * normal[2])
    if abs(approach) < 1e-9 * max(1.0, normal_length * math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])):
        return False
    t_imp = -(normal[0] * p[0] + normal[2] * p[2]) / approach
    out[3] = t_imp
    for a in range(3):
        out[a] = p[a] + v[a] * t_imp + 0.5 * g[a] * t_imp * t_imp
    if covariance.shape[0] == 6:
        # J = [D R_bw, t D R_bw] with D = I + (v + g t) dt_dp^T, dt_dp = -n / (n.v)
        jacobian = np.empty((3, 6))
        for a in range(3):
            velocity = v[a] + g[a] * t_imp
            for k in range(3):  # (D R_bw)[a, k] = R_bw[a, k] + velocity_a (dt_dp . R_bw[:, k])
                along = -(normal[0] * T_world_base[k, 0] + normal[2] * T_world_base[k, 2]) / approach
                jacobian[a, k] = T_world_base[k, a] + velocity * along
                jacobian[a, 3 + k] = t_imp * jacobian[a, k]
        trace = 0.0
        for a in range(3):
            for i in range(6):
                for j in range(6):
                    trace += jacobian[a, i] * covariance[i, j] * jacobian[a, j]
        out[4] = math.sqrt(max(0.0, trace))
    return True


class MedianImpactFilter:
    """Component-wise median of the latest ``window`` impact estimates of the current throw."""

    def __init__(self, window: int):
        if window < 1:
            raise ValueError(f"median window must be >= 1, got {window}")
        self._estimates: deque[tuple[float, ...]] = deque(maxlen=window)
        self._median: np.ndarray | None = None  # taken once per push: it is read every update

    def __len__(self) -> int:
        return len(self._estimates)

    def push(self, estimate: np.ndarray) -> np.ndarray:
        """Add one estimate and return the filtered impact point."""
        self._estimates.append(tuple(np.asarray(estimate, dtype=float).tolist()))
        # np.median's value (the impacts are finite: acceptance.py refuses others), sorted in Python: a few
        # points (np.stack and np.sort cost 0.03 ms a push in the frontend, 12 -> 5 us on their own)
        middle = len(self._estimates) // 2
        median = []
        for values in zip(*self._estimates):
            ordered = sorted(values)
            median.append(ordered[middle] if len(ordered) % 2 else 0.5 * (ordered[middle - 1] + ordered[middle]))
        self._median = np.array(median)
        return self.value()

    def value(self) -> np.ndarray | None:
        """Current median, or None before the first estimate."""
        return None if self._median is None else self._median.copy()

    def reset(self) -> None:
        """Forget the throw (a new one has started)."""
        self._estimates.clear()
        self._median = None
