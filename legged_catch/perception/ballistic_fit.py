"""Refit the throw's parabola to the detections' bearings, with gravity and loose size-based ranges.

Seen from a camera of known pose, a ballistic arc is metrically observable from its bearings
alone because gravity is known: scaling the arc about the camera would scale its drop too. The
size-based range of a slow lob is a few per cent off, mostly too far, with the same sign over
many windows, while its bearing is good to about a pixel. The refit therefore minimises the
robust reprojection error of the RANSAC inliers (normalised image coordinates in each
detection's camera) plus their size-based ranges, trusted loosely and one-sidedly, with a
shared range bias as a seventh unknown under a weak prior. Measured (docs/experiments/perception.md): on a
synthetic lob whose ranges are all 8 % off the impact comes out right although most of that
bias is kept (an arc that matches the bearings crosses the catching plane, near the camera,
close to the true crossing), and on the simulated throws holding the bias at zero changes
one throw in 240: the gain is the bearing weighting, not a scale from gravity.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from scipy.optimize import least_squares

from legged_catch.perception.trajectory import GRAVITY_WORLD_M_S2


@dataclass(frozen=True)
class BallisticFitConfig:
    """Noise model and solver of the gravity refit.

    ``bearing_sigma_px``: ball-centre noise (pixels at the mean focal length). The size-based
    range's relative error is modelled as a bias shared by the throw's detections (they hold
    their sign over many windows; ``depth_bias_sigma``), estimated as a seventh unknown, plus
    independent noise per detection: ``depth_noise_sigma`` (measured MAD 2.8 %, about 4 % std)
    for ranges that read closer than the fit and ``depth_far_sigma`` for those that read
    farther, since a fragment of the ball reads too small, hence too far (docs/experiments/perception.md).
    """

    enabled: bool = True
    bearing_sigma_px: float = 1.5
    depth_noise_sigma: float = 0.04
    depth_far_sigma: float = 0.12  # ranges that read farther than the fit: fragments (one-sided errors)
    depth_bias_sigma: float = 0.02
    loss: Literal["linear", "soft_l1", "huber", "cauchy"] = "soft_l1"
    loss_scale: float = 2.0  # residuals (in sigmas) beyond which the loss grows only linearly
    max_evaluations: int = 30

    def __post_init__(self) -> None:
        for name in ("bearing_sigma_px", "depth_noise_sigma", "depth_far_sigma", "depth_bias_sigma", "loss_scale"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        if self.loss not in ("linear", "soft_l1", "huber", "cauchy"):
            raise ValueError(f"loss must be linear, soft_l1, huber or cauchy, got {self.loss!r}")
        if self.max_evaluations < 1:
            raise ValueError(f"max_evaluations must be >= 1, got {self.max_evaluations}")


class BallisticFit(NamedTuple):
    """The refitted parabola and the Gauss-Newton covariance (6, 6) of (p0, v0) under the noise
    model (the shared size bias marginalised out): what the fit itself says it knows."""

    p0: np.ndarray
    v0: np.ndarray
    covariance: np.ndarray


def _check_inputs(tau, points, rotations, positions, initial) -> None:
    n = tau.shape[0]
    if tau.ndim != 1 or points.shape != (n, 3) or rotations.shape != (n, 3, 3) or positions.shape != (n, 3):
        raise ValueError(
            f"need (N,) times, (N, 3) points, (N, 3, 3) rotations and (N, 3) camera positions, "
            f"got {tau.shape}, {points.shape}, {rotations.shape}, {positions.shape}"
        )
    if initial.shape != (6,):
        raise ValueError(f"initial guess must be (p0, v0) of shape (3,) each, got {initial.size} values")
    for name, array in (("times", tau), ("points", points), ("rotations", rotations), ("camera positions", positions), ("initial guess", initial)):
        if not np.isfinite(array).all():
            raise ValueError(f"{name} contain NaN or inf")


def fit_ballistic(
    tau: np.ndarray,
    points_world: np.ndarray,
    rotations_wc: np.ndarray,
    camera_positions: np.ndarray,
    initial: tuple[np.ndarray, np.ndarray],
    focal_px: float,
    config: BallisticFitConfig,
    gravity=GRAVITY_WORLD_M_S2,
) -> BallisticFit | None:
    """(p0, v0) of ``p(tau) = p0 + v0 tau + g tau^2 / 2`` fitted to the bearings of the detections.

    ``tau`` (N,) seconds from the trajectory's t0; ``points_world`` (N, 3) the size-based
    detections, seen by cameras with rotations ``rotations_wc`` (N, 3, 3) and centres
    ``camera_positions`` (N, 3); their bearings are the observations and their ranges the
    prior. None when there are fewer than 3 distinct times (bearings of two detections do not
    fix a parabola), a detection lies behind its camera, or the solver fails
    (reaching ``max_evaluations`` keeps the improved fit).
    """
    tau, points = np.asarray(tau, dtype=float), np.asarray(points_world, dtype=float)
    rotations, positions = np.asarray(rotations_wc, dtype=float), np.asarray(camera_positions, dtype=float)
    start = np.concatenate([np.asarray(initial[0], dtype=float).ravel(), np.asarray(initial[1], dtype=float).ravel()])
    _check_inputs(tau, points, rotations, positions, start)
    if not (np.isfinite(focal_px) and focal_px > 0):
        raise ValueError(f"focal_px must be a positive number of pixels, got {focal_px}")
    if np.unique(tau).size < 3:
        return None
    observed = np.einsum("nji,nj->ni", rotations, points - positions)  # R^T (p - c): camera frame
    if not (observed[:, 2] > 0).all():
        return None
    image_xy = observed[:, :2] / observed[:, 2:]
    log_range = 0.5 * np.log(np.einsum("ni,ni->n", observed, observed))
    gravity_term = 0.5 * np.asarray(gravity, dtype=float) * tau[:, None] ** 2 - positions
    to_camera = np.ascontiguousarray(rotations.transpose(0, 2, 1))  # R^T: dq/dp0
    n = tau.size
    bearing_weight = focal_px / config.bearing_sigma_px
    bias_weight = 1.0 / config.depth_bias_sigma
    times = np.concatenate([np.repeat(tau, 2), tau])[:, None]
    last = {}  # scipy asks for the Jacobian at the point whose residuals it just took: share the work

    def evaluate(params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Camera-frame ball positions q, log ranges and the range weights (one-sided noise) at ``params``."""
        if last.get("params") is None or not np.array_equal(last["params"], params):
            relative = params[:3] + params[3:6] * tau[:, None] + gravity_term
            q = np.matmul(to_camera, relative[:, :, None])[:, :, 0]
            log_q = 0.5 * np.log(np.einsum("ni,ni->n", q, q))
            weights = np.where(log_q + params[6] < log_range, 1.0 / config.depth_far_sigma, 1.0 / config.depth_noise_sigma)
            last.update(params=params.copy(), state=(q, log_q, weights))
        return last["state"]

    def residuals(params: np.ndarray) -> np.ndarray:
        q, log_q, weights = evaluate(params)
        out = np.empty(3 * n + 1)
        out[: 2 * n] = ((q[:, :2] / q[:, 2:] - image_xy) * bearing_weight).ravel()
        out[2 * n : 3 * n] = (log_q + params[6] - log_range) * weights
        out[3 * n] = params[6] * bias_weight
        return out

    def jacobian(params: np.ndarray) -> np.ndarray:
        q, _, weights = evaluate(params)
        inverse_z = 1.0 / q[:, 2]
        # d(q_xy / q_z)/dq and d(log |q|)/dq, then dq/dp0 = R^T and dq/dv0 = tau R^T.
        d_image = np.zeros((n, 2, 3))
        d_image[:, 0, 0] = d_image[:, 1, 1] = inverse_z
        d_image[:, :, 2] = -q[:, :2] * (inverse_z * inverse_z)[:, None]
        out = np.zeros((3 * n + 1, 7))
        out[: 2 * n, :3] = np.matmul(d_image, to_camera).reshape(2 * n, 3) * bearing_weight
        d_log = q / np.einsum("ni,ni->n", q, q)[:, None]
        out[2 * n : 3 * n, :3] = np.matmul(d_log[:, None, :], to_camera)[:, 0] * weights[:, None]
        out[: 3 * n, 3:6] = out[: 3 * n, :3] * times
        out[2 * n : 3 * n, 6] = weights
        out[3 * n, 6] = bias_weight
        return out

    start = np.append(start, 0.0)  # no size bias
    result = least_squares(residuals, start, jac=jacobian, loss=config.loss, f_scale=config.loss_scale, max_nfev=config.max_evaluations, x_scale="jac")
    if result.status < 0 or not np.isfinite(result.x).all() or not (evaluate(result.x)[0][:, 2] > 0).all():
        return None
    # Residuals are in units of their sigmas, so (J^T J)^-1 is the covariance (robust weights in J).
    covariance = np.linalg.pinv(result.jac.T @ result.jac)[:6, :6]
    return BallisticFit(result.x[:3], result.x[3:6], covariance)
