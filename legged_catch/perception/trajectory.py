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
    batch_size: int = 16  # hypotheses scored together (vectorised) between adaptive-count updates
    seed: int = 0
    # "euclidean": the paper's refit; "lambda": weight the refit with the inlier metric too, so
    # that the noisy monocular depth counts less than the bearing (and gravity's curvature).
    refit_metric: Literal["euclidean", "lambda"] = "euclidean"


def required_iterations(inlier_ratio: float, confidence: float, max_iterations: int) -> int:
    """Iterations needed so that a pair of inliers is drawn with probability ``confidence``."""
    pair_ratio = inlier_ratio**2
    if pair_ratio >= 1.0:
        return 1
    if pair_ratio <= 0.0:
        return max_iterations
    return int(min(max_iterations, np.ceil(np.log(1.0 - confidence) / np.log(1.0 - pair_ratio))))


def weighted_residuals(residuals: np.ndarray, rotations_wc: np.ndarray, config: RansacConfig) -> np.ndarray:
    """||r||_Lambda for residuals (..., N, 3) of points whose cameras had rotations (N, 3, 3)."""
    in_camera = np.einsum("nji,...nj->...ni", rotations_wc, residuals)  # R_WC^T r
    scale = 1.0 / np.array([config.sigma_xy2, config.sigma_xy2, config.sigma_z2])
    return np.sqrt(np.einsum("...i,i,...i->...", in_camera, scale, in_camera))


def _pair_solutions(tau: np.ndarray, points: np.ndarray, i: np.ndarray, j: np.ndarray, gravity: np.ndarray):
    """(p0, v0) of the parabolas through the point pairs (i, j), shapes (B, 3)."""
    gravity_term = 0.5 * gravity * tau[:, None] ** 2
    shifted = points - gravity_term  # = p0 + v0 tau
    dt = (tau[j] - tau[i])[:, None]
    v0 = (shifted[j] - shifted[i]) / dt
    p0 = shifted[i] - v0 * tau[i][:, None]
    return p0, v0


def least_squares_parabola(
    tau: np.ndarray, points: np.ndarray, gravity: np.ndarray, metrics: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form (p0, v0) minimising the squared residuals of ``points`` at times ``tau`` (s).

    ``metrics`` (N, 3, 3) weights each residual as r^T M r (the inlier metric Lambda); None is
    the plain Euclidean fit of the paper.
    """
    targets = points - 0.5 * gravity * tau[:, None] ** 2  # = p0 + v0 tau
    if metrics is None:
        design = np.column_stack([np.ones_like(tau), tau])
        solution, *_ = np.linalg.lstsq(design, targets, rcond=None)
        return solution[0], solution[1]
    # Normal equations of sum_j (q_j - p0 - v0 t_j)^T M_j (q_j - p0 - v0 t_j) in (p0, v0).
    t = tau[:, None, None]
    normal = np.block([[metrics.sum(0), (t * metrics).sum(0)], [(t * metrics).sum(0), (t**2 * metrics).sum(0)]])
    weighted = np.einsum("nij,nj->ni", metrics, targets)
    rhs = np.concatenate([weighted.sum(0), (tau[:, None] * weighted).sum(0)])
    solution = np.linalg.solve(normal, rhs)
    return solution[:3], solution[3:]


def inlier_metrics(rotations_wc: np.ndarray, config: "RansacConfig") -> np.ndarray:
    """Lambda = R_WC diag(s_xy^2, s_xy^2, s_z^2)^-1 R_WC^T for each camera rotation (N, 3, 3)."""
    inverse_variances = 1.0 / np.array([config.sigma_xy2, config.sigma_xy2, config.sigma_z2])
    return np.einsum("nij,j,nkj->nik", rotations_wc, inverse_variances, rotations_wc)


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
    points = np.asarray(points_world, dtype=float)
    n = t_us.shape[0]
    if points.shape != (n, 3) or rotations_wc.shape != (n, 3, 3):
        raise ValueError(f"need (N,) times, (N, 3) points and (N, 3, 3) rotations, got {t_us.shape}, {points.shape}, {rotations_wc.shape}")
    no_inliers = np.zeros(n, dtype=bool)
    if n < 2 or np.unique(t_us).size < 2:
        return None, no_inliers
    gravity = np.asarray(gravity, dtype=float)
    t0_us = int(t_us[0])
    tau = (t_us - t0_us) * 1e-6
    best_mask, best_count = no_inliers, 0
    needed, done = config.max_iterations, 0
    while done < needed:
        batch = min(config.batch_size, needed - done)
        i = rng.integers(0, n, size=batch)
        j = (i + rng.integers(1, n, size=batch)) % n  # j != i
        distinct = tau[i] != tau[j]
        done += batch
        if not distinct.any():
            continue
        p0, v0 = _pair_solutions(tau, points, i[distinct], j[distinct], gravity)
        predicted = p0[:, None, :] + v0[:, None, :] * tau[None, :, None] + 0.5 * gravity * tau[None, :, None] ** 2
        inliers = weighted_residuals(points[None] - predicted, rotations_wc, config) <= config.inlier_threshold_m
        counts = inliers.sum(axis=1)
        top = int(np.argmax(counts))
        if counts[top] > best_count:
            best_count, best_mask = int(counts[top]), inliers[top]
            needed = required_iterations(best_count / n, config.confidence, config.max_iterations)
    if best_count < 2 or np.unique(tau[best_mask]).size < 2:
        return None, best_mask
    metrics = inlier_metrics(rotations_wc[best_mask], config) if config.refit_metric == "lambda" else None
    p0, v0 = least_squares_parabola(tau[best_mask], points[best_mask], gravity, metrics)
    return Trajectory(p0=p0, v0=v0, t0_us=t0_us), best_mask
