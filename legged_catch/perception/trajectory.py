"""Ballistic trajectory from noisy 3D detections: RANSAC over point pairs, then least squares.

Two detections fix ``p(t) = p0 + v0 t + g t^2 / 2`` exactly (g known). A hypothesis' inliers
are the points within ``theta`` of it in the camera-aligned metric
``Lambda = R_WC diag(s_xy^2, s_xy^2, s_z^2)^-1 R_WC^T``, which tolerates the larger depth error
of monocular detections. The iteration count adapts to the best inlier ratio so far, and the
final least-squares refit uses the inliers of the *best* hypothesis (paper Sec. IV-A).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numba
import numpy as np

GRAVITY_WORLD_M_S2 = (0.0, 0.0, -9.81)


class Trajectory(NamedTuple):
    """World-frame parabola ``p(t) = p0 + v0 (t - t0) + g (t - t0)^2 / 2``; unpacks as (p0, v0, t0_us)."""

    p0: np.ndarray
    v0: np.ndarray
    t0_us: int

    def position(self, t_us, gravity=GRAVITY_WORLD_M_S2) -> np.ndarray:
        """Positions (..., 3) at times ``t_us``."""
        tau = (np.asarray(t_us, dtype=float)[..., None] - self.t0_us) * 1e-6
        return self.p0 + self.v0 * tau + 0.5 * np.asarray(gravity) * tau**2


@dataclass(frozen=True)
class RansacConfig:
    """Inlier metric and iteration policy (paper: sigma_xy^2 = 1, sigma_z^2 = 5; reference: 0.25 m, 0.99, 100)."""

    inlier_threshold_m: float = 0.25
    sigma_xy2: float = 1.0
    # Paper: 5 (a depth gate of 0.25 m * sqrt(5) = 0.56 m). With the unbiased across-motion size
    # (DepthConfig) the depth noise is about 4.6 % (0.12 m at 2.5 m), and what remains beyond it
    # is one-sided: a segmentation that lost part of the ball reads it too far. A gate of
    # 0.25 m * sqrt(2) = 0.35 m (3 sigma at 2.5 m) drops those; docs/experiments/perception.md has the numbers.
    sigma_z2: float = 2.0
    confidence: float = 0.99
    max_iterations: int = 100
    batch_size: int = 16  # hypotheses scored together (one compiled call) between adaptive-count updates
    seed: int = 0
    # "euclidean": the paper's refit; "lambda": weight the refit with the inlier metric too, so
    # that the noisy monocular depth counts less than the bearing (and gravity's curvature).
    refit_metric: Literal["euclidean", "lambda"] = "euclidean"

    @property
    def inverse_variances(self) -> np.ndarray:
        """The inlier metric's weights of the camera axes x, y and z (the optical axis)."""
        return 1.0 / np.array([self.sigma_xy2, self.sigma_xy2, self.sigma_z2])


def required_iterations(inlier_ratio: float, confidence: float, max_iterations: int) -> int:
    """Iterations needed so that a pair of inliers is drawn with probability ``confidence``."""
    pair_ratio = inlier_ratio**2
    if pair_ratio >= 1.0:
        return 1
    if pair_ratio <= 0.0:
        return max_iterations
    return int(min(max_iterations, np.ceil(np.log(1.0 - confidence) / np.log(1.0 - pair_ratio))))


# Compiled (or loaded from numba's cache) at import. In numpy a batch of hypotheses was about
# 15 array operations with (B, N, 3) temporaries; compiled, a point's distance is a few scalars.
@numba.njit("f8[:, ::1](f8[::1], f8[:, ::1], f8[:, :, ::1], i8[::1], i8[::1], f8[::1], f8[::1])", cache=True, nogil=True)
def pair_distances(tau: np.ndarray, points: np.ndarray, rotations_wc: np.ndarray, i: np.ndarray, j: np.ndarray,
                   gravity: np.ndarray, inverse_variances: np.ndarray) -> np.ndarray:
    """||p_n - x_b(tau_n)||_Lambda (B, N): the distance of every point from the parabola x_b
    through the point pair (i_b, j_b) (of distinct times), under Lambda = R_WC
    diag(inverse_variances) R_WC^T of each point's camera (the residual turned into the camera,
    its components weighted)."""
    n, b = tau.size, i.size
    shifted = np.empty((n, 3))  # points - g tau^2 / 2 = p0 + v0 tau
    for k in range(n):
        for a in range(3):
            shifted[k, a] = points[k, a] - 0.5 * gravity[a] * tau[k] ** 2
    distances = np.empty((b, n))
    p0, v0, residual = np.empty(3), np.empty(3), np.empty(3)
    for h in range(b):
        dt = tau[j[h]] - tau[i[h]]
        for a in range(3):
            v0[a] = (shifted[j[h], a] - shifted[i[h], a]) / dt
            p0[a] = shifted[i[h], a] - v0[a] * tau[i[h]]
        for k in range(n):
            for a in range(3):
                residual[a] = points[k, a] - (p0[a] + v0[a] * tau[k] + 0.5 * gravity[a] * tau[k] ** 2)
            total = 0.0
            for c in range(3):  # (R_WC^T r)_c: the residual along camera axis c
                along = rotations_wc[k, 0, c] * residual[0] + rotations_wc[k, 1, c] * residual[1] + rotations_wc[k, 2, c] * residual[2]
                total += along * inverse_variances[c] * along
            distances[h, k] = np.sqrt(total)
    return distances


@numba.njit("i8(f8[::1], f8[:, ::1], f8[:, :, ::1], i8[::1], i8[::1], f8[::1], f8[::1], f8, b1[::1])", cache=True, nogil=True)
def best_inliers(tau: np.ndarray, points: np.ndarray, rotations_wc: np.ndarray, i: np.ndarray, j: np.ndarray, gravity: np.ndarray,
                 inverse_variances: np.ndarray, threshold: float, mask: np.ndarray) -> int:
    """Of the hypotheses (i_b, j_b) with distinct times, the first with the most points within
    ``threshold`` (:func:`pair_distances`): its inlier count, its inliers written into ``mask``
    (N,); -1 (``mask`` untouched) if no pair has distinct times. One call per batch: the
    selection and counting in numpy were a handful of calls on (B, N) arrays."""
    distinct = np.empty(i.size, np.int64)
    n_distinct = 0
    for h in range(i.size):
        if tau[i[h]] != tau[j[h]]:
            distinct[n_distinct] = h
            n_distinct += 1
    if n_distinct == 0:
        return -1
    distances = pair_distances(tau, points, rotations_wc, i[distinct[:n_distinct]], j[distinct[:n_distinct]], gravity, inverse_variances)
    best, best_count = 0, -1
    for h in range(n_distinct):
        count = 0
        for k in range(tau.size):
            count += distances[h, k] <= threshold
        if count > best_count:
            best, best_count = h, count
    for k in range(tau.size):
        mask[k] = distances[best, k] <= threshold
    return best_count


@numba.njit("b1(f8[::1])", cache=True, nogil=True)
def _varies(values: np.ndarray) -> bool:
    """Whether ``values`` holds two different values (numpy's comparison and any: 0.01 ms in the frontend)."""
    for i in range(1, values.size):
        if values[i] != values[0]:
            return True
    return False


@numba.njit("void(f8[::1], f8[:, ::1], f8[::1], f8[::1], f8[::1])", cache=True, nogil=True)
def _line_fit(tau: np.ndarray, points: np.ndarray, gravity: np.ndarray, p0: np.ndarray, v0: np.ndarray) -> None:
    """The Euclidean least-squares (p0, v0) of ``points - g tau^2 / 2 = p0 + v0 tau`` (at least
    two distinct times), about the mean time: a line fit per axis in closed form (np.linalg.lstsq
    of the (N, 2) design cost 0.03-0.05 ms a call, about as much as the RANSAC it follows)."""
    n = tau.size
    mean_tau = 0.0
    for k in range(n):
        mean_tau += tau[k]
    mean_tau /= n
    spread = 0.0
    for k in range(n):
        spread += (tau[k] - mean_tau) ** 2
    for a in range(3):
        mean_target, covariance = 0.0, 0.0
        for k in range(n):
            mean_target += points[k, a] - 0.5 * gravity[a] * tau[k] ** 2
        mean_target /= n
        for k in range(n):
            covariance += (tau[k] - mean_tau) * (points[k, a] - 0.5 * gravity[a] * tau[k] ** 2 - mean_target)
        v0[a] = covariance / spread
        p0[a] = mean_target - v0[a] * mean_tau


def least_squares_parabola(
    tau: np.ndarray, points: np.ndarray, gravity: np.ndarray, metrics: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form (p0, v0) minimising the squared residuals of ``points`` at times ``tau`` (s).

    ``metrics`` (N, 3, 3) weights each residual as r^T M r (the inlier metric Lambda); None is
    the plain Euclidean fit of the paper.
    """
    if metrics is None:
        p0, v0 = np.empty(3), np.empty(3)
        _line_fit(np.ascontiguousarray(tau, dtype=float), np.ascontiguousarray(points, dtype=float), np.ascontiguousarray(gravity, dtype=float), p0, v0)
        return p0, v0
    targets = points - 0.5 * gravity * tau[:, None] ** 2  # = p0 + v0 tau
    # Normal equations of sum_j (q_j - p0 - v0 t_j)^T M_j (q_j - p0 - v0 t_j) in (p0, v0).
    t = tau[:, None, None]
    normal = np.block([[metrics.sum(0), (t * metrics).sum(0)], [(t * metrics).sum(0), (t**2 * metrics).sum(0)]])
    weighted = np.einsum("nij,nj->ni", metrics, targets)
    rhs = np.concatenate([weighted.sum(0), (tau[:, None] * weighted).sum(0)])
    solution = np.linalg.solve(normal, rhs)
    return solution[:3], solution[3:]


def inlier_metrics(rotations_wc: np.ndarray, config: "RansacConfig") -> np.ndarray:
    """Lambda = R_WC diag(s_xy^2, s_xy^2, s_z^2)^-1 R_WC^T for each camera rotation (N, 3, 3)."""
    return np.einsum("nij,j,nkj->nik", rotations_wc, config.inverse_variances, rotations_wc)


def fit_trajectory(
    t_us: np.ndarray,
    points_world: np.ndarray,
    rotations_wc: np.ndarray,
    config: RansacConfig,
    rng: np.random.Generator,
    gravity=GRAVITY_WORLD_M_S2,
) -> tuple[Trajectory | None, np.ndarray]:
    """RANSAC + refit; returns the trajectory (t0 = first detection) and the best inlier mask."""
    t_us = np.asarray(t_us, dtype=np.int64)
    points = np.ascontiguousarray(points_world, dtype=float)
    n = t_us.shape[0]
    if points.shape != (n, 3) or rotations_wc.shape != (n, 3, 3):
        raise ValueError(f"need (N,) times, (N, 3) points and (N, 3, 3) rotations, got {t_us.shape}, {points.shape}, {rotations_wc.shape}")
    no_inliers = np.zeros(n, dtype=bool)
    if n < 2:
        return None, no_inliers
    t0_us = int(t_us[0])
    tau = (t_us - t0_us) * 1e-6
    if not _varies(tau):  # a parabola needs two distinct times
        return None, no_inliers
    gravity = np.ascontiguousarray(gravity, dtype=float)
    rotations, inverse_variances = np.ascontiguousarray(rotations_wc, dtype=float), config.inverse_variances
    best_mask, best_count = no_inliers, 0
    needed, done = config.max_iterations, 0
    while done < needed:
        batch = min(config.batch_size, needed - done)
        i = rng.integers(0, n, size=batch)
        j = (i + rng.integers(1, n, size=batch)) % n  # j != i
        done += batch
        mask = np.empty(n, dtype=bool)
        count = best_inliers(tau, points, rotations, i, j, gravity, inverse_variances, config.inlier_threshold_m, mask)
        if count > best_count:
            best_count, best_mask = count, mask
            needed = required_iterations(best_count / n, config.confidence, config.max_iterations)
    inlier_tau = tau[best_mask]
    if best_count < 2 or not _varies(inlier_tau):
        return None, best_mask
    metrics = inlier_metrics(rotations_wc[best_mask], config) if config.refit_metric == "lambda" else None
    p0, v0 = least_squares_parabola(inlier_tau, points[best_mask], gravity, metrics)
    return Trajectory(p0=p0, v0=v0, t0_us=t0_us), best_mask
