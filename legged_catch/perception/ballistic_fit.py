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

The solver is Gauss-Newton on the 7 unknowns (Levenberg-Marquardt damping after a step that
does not lower the cost) with the robust loss folded into the normal equations as
scipy.optimize.least_squares folds it into its Jacobian, compiled (numba), and it stops when
the step left is 1e-4 of the fit's own standard deviation. It finds scipy's optimum at about a
fifteenth of the CPU: on a problem of at most 151 x 7 scipy's 'trf' spends most of its 1.5 ms
in its own per-iteration work, the same Gauss-Newton in numpy in tens of small array
operations per iteration (0.35-0.6 ms), and 'lm' has no robust loss
(docs/experiments/perception_realtime.md, session 12).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numba
import numpy as np

from legged_catch.perception.trajectory import GRAVITY_WORLD_M_S2

_LINEAR, _SOFT_L1, _HUBER, _CAUCHY = range(4)
# scipy.optimize.least_squares' robust losses, by name: codes of _loss.
LOSSES: dict[str, int] = {"linear": _LINEAR, "soft_l1": _SOFT_L1, "huber": _HUBER, "cauchy": _CAUCHY}
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class BallisticFitConfig:
    """Noise model and solver of the gravity refit.

    ``bearing_sigma_px``: ball-centre noise (pixels at the mean focal length). The size-based
    range's relative error is modelled as a bias shared by the throw's detections (they hold
    their sign over many windows; ``depth_bias_sigma``), estimated as a seventh unknown, plus
    independent noise per detection: ``depth_noise_sigma`` for ranges that read closer than the fit and
    ``depth_far_sigma`` for those that read farther, since a fragment of the ball reads too small, hence
    too far. A detection may bring its own noise (``fit_ballistic``'s ``range_sigma``: the rim fit's covariance,
    rim_fit.py), which replaces ``depth_noise_sigma`` and scales ``depth_far_sigma`` alike. The defaults are for
    ranges refined by the rim's events without it (MAD about 1 %, a rare fragment left); for the mask's extent
    alone (``RimFitConfig(enabled=False)``: MAD about 3-4 %, a tail of fragments) ``MASK_RANGE_NOISE``
    (docs/experiments/perception.md: "Bearings and gravity", and session 20).
    The solver stops when the Gauss-Newton step left is under ``step_tolerance`` of the fit's own
    standard deviation along it (the Newton decrement), or after ``max_evaluations`` of the cost.
    """

    enabled: bool = True
    bearing_sigma_px: float = 1.5
    depth_noise_sigma: float = 0.015
    depth_far_sigma: float = 0.03  # ranges that read farther than the fit: fragments (one-sided errors)
    depth_bias_sigma: float = 0.02
    loss: Literal["linear", "soft_l1", "huber", "cauchy"] = "soft_l1"
    loss_scale: float = 2.0  # residuals (in sigmas) beyond which the loss grows only linearly
    max_evaluations: int = 30
    step_tolerance: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("bearing_sigma_px", "depth_noise_sigma", "depth_far_sigma", "depth_bias_sigma", "loss_scale", "step_tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        if self.loss not in LOSSES:
            raise ValueError(f"loss must be one of {', '.join(LOSSES)}, got {self.loss!r}")
        if self.max_evaluations < 1:
            raise ValueError(f"max_evaluations must be >= 1, got {self.max_evaluations}")


# The range noise model for sizes read from the mask alone (RimFitConfig(enabled=False)): BallisticFitConfig(**MASK_RANGE_NOISE).
MASK_RANGE_NOISE = {"depth_noise_sigma": 0.04, "depth_far_sigma": 0.12}


class BallisticFit(NamedTuple):
    """The refitted parabola and the Gauss-Newton covariance (6, 6) of (p0, v0) under the noise
    model (the shared size bias marginalised out): what the fit itself says it knows."""

    p0: np.ndarray
    v0: np.ndarray
    covariance: np.ndarray


@numba.njit("b1(f8[:], f8[:, :], f8[:, :, :], f8[:, :], f8[:])", cache=True, nogil=True)
def _all_finite(tau, points, rotations, positions, initial) -> bool:
    """Whether every value of the refit's inputs is finite."""
    finite = True
    for array in (tau, initial):
        for i in range(array.shape[0]):
            finite &= np.isfinite(array[i])
    for array in (points, positions):
        for i in range(array.shape[0]):
            for k in range(array.shape[1]):
                finite &= np.isfinite(array[i, k])
    for i in range(rotations.shape[0]):
        for j in range(3):
            for k in range(3):
                finite &= np.isfinite(rotations[i, j, k])
    return finite


def _check_inputs(tau, points, rotations, positions, initial) -> None:
    n = tau.shape[0]
    if tau.ndim != 1 or points.shape != (n, 3) or rotations.shape != (n, 3, 3) or positions.shape != (n, 3):
        raise ValueError(
            f"need (N,) times, (N, 3) points, (N, 3, 3) rotations and (N, 3) camera positions, "
            f"got {tau.shape}, {points.shape}, {rotations.shape}, {positions.shape}"
        )
    if initial.shape != (6,):
        raise ValueError(f"initial guess must be (p0, v0) of shape (3,) each, got {initial.size} values")
    if _all_finite(tau, points, rotations, positions, initial):  # one compiled pass (five numpy checks: 10 us)
        return
    for name, array in (("times", tau), ("points", points), ("rotations", rotations), ("camera positions", positions), ("initial guess", initial)):
        if not np.isfinite(array).all():
            raise ValueError(f"{name} contain NaN or inf")


_NO_BIAS = np.zeros(1)  # the size bias' start


def fit_ballistic(
    tau: np.ndarray,
    points_world: np.ndarray,
    rotations_wc: np.ndarray,
    camera_positions: np.ndarray,
    initial: tuple[np.ndarray, np.ndarray],
    focal_px: float,
    config: BallisticFitConfig,
    gravity=GRAVITY_WORLD_M_S2,
    range_sigma: np.ndarray | None = None,
) -> BallisticFit | None:
    """(p0, v0) of ``p(tau) = p0 + v0 tau + g tau^2 / 2`` fitted to the bearings of the detections.

    ``tau`` (N,) seconds from the trajectory's t0; ``points_world`` (N, 3) the size-based
    detections, seen by cameras with rotations ``rotations_wc`` (N, 3, 3) and centres
    ``camera_positions`` (N, 3); their bearings are the observations and their ranges the
    prior. ``range_sigma`` (N,): each range's own relative noise, for those that read closer than the fit
    (those that read farther: times ``depth_far_sigma / depth_noise_sigma``); NaN or None: the config's.
    None when there are fewer than 3 distinct times (bearings of two detections do not
    fix a parabola), a detection lies behind its camera or the start puts the ball behind one,
    or the normal equations are singular (reaching ``max_evaluations`` keeps the improved fit).
    """
    tau, points = np.asarray(tau, dtype=float), np.asarray(points_world, dtype=float)
    rotations, positions = np.asarray(rotations_wc, dtype=float), np.asarray(camera_positions, dtype=float)
    start = np.concatenate([np.asarray(initial[0], dtype=float).ravel(), np.asarray(initial[1], dtype=float).ravel(), _NO_BIAS])  # and the size bias
    _check_inputs(tau, points, rotations, positions, start[:-1])
    if not (np.isfinite(focal_px) and focal_px > 0):
        raise ValueError(f"focal_px must be a positive number of pixels, got {focal_px}")
    if len(set(tau.tolist())) < 3:  # distinct times (np.unique costs more on a few dozen)
        return None
    n = tau.shape[0]
    image_xy, log_range, gravity_term, to_camera = np.empty((n, 2)), np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
    if not _observations(tau, points, rotations, positions, np.asarray(gravity, dtype=float).reshape(3), image_xy, log_range, gravity_term, to_camera):
        return None
    weights = np.array([focal_px / config.bearing_sigma_px, 1.0 / config.depth_bias_sigma])
    own = np.full(n, np.nan) if range_sigma is None else np.ascontiguousarray(range_sigma, dtype=float)
    if own.shape != (n,):
        raise ValueError(f"range_sigma must be (N,) = ({n},), got {own.shape}")
    range_weights = np.empty((n, 2))
    if not _range_weights(own, config.depth_noise_sigma, config.depth_far_sigma, range_weights):
        raise ValueError("range_sigma must be positive (or NaN: the config's)")
    params, inverse_hessian = np.empty(7), np.empty((7, 7))
    if not _minimise(
        start, tau, image_xy, log_range, gravity_term, to_camera,
        weights, range_weights, config.loss_scale**2, LOSSES[config.loss], config.max_evaluations, config.step_tolerance**2, params, inverse_hessian,
    ):
        return None
    # Residuals are in units of their sigmas, so (J^T J)^-1 is the covariance (robust weights in J).
    return BallisticFit(params[:3], params[3:6], inverse_hessian[:6, :6])


@numba.njit("b1(f8[::1], f8, f8, f8[:, ::1])", cache=True, nogil=True)
def _range_weights(own: np.ndarray, near_sigma: float, far_sigma: float, out: np.ndarray) -> bool:
    """Each range's weights (``out`` (N, 2): read closer / farther than the fit) from its own noise ``own``
    (N,; NaN: the config's ``near_sigma`` and ``far_sigma``); False if one is not positive. Compiled: in numpy
    the mask and its gathers were a dozen small calls per refit."""
    ratio = far_sigma / near_sigma
    for i in range(own.size):
        sigma = own[i]
        if np.isnan(sigma):
            out[i, 0], out[i, 1] = 1.0 / near_sigma, 1.0 / far_sigma
        elif sigma > 0.0:
            out[i, 0], out[i, 1] = 1.0 / sigma, 1.0 / (sigma * ratio)
        else:
            return False
    return True


# Compiled (or loaded from numba's cache) at import: in numpy the camera-frame observations were
# about ten array operations (two einsums, the log, slices, a transposed copy) per refit.
@numba.njit("b1(f8[:], f8[:, :], f8[:, :, :], f8[:, :], f8[::1], f8[:, ::1], f8[::1], f8[:, ::1], f8[:, :, ::1])", cache=True, nogil=True)
def _observations(tau, points, rotations, positions, gravity, image_xy, log_range, gravity_term, to_camera) -> bool:
    """What the solver fits, per detection: the normalised image coordinates and the log range of
    the detection in its camera (R^T (p - c)), the term g tau^2 / 2 - c, and R^T; False (some
    written) if a detection lies behind its camera. In numpy's order of operations."""
    q = np.empty(3)
    for i in range(tau.shape[0]):
        for a in range(3):
            q[a] = 0.0
            for k in range(3):
                q[a] += rotations[i, k, a] * (points[i, k] - positions[i, k])
                to_camera[i, a, k] = rotations[i, k, a]
            gravity_term[i, a] = 0.5 * gravity[a] * (tau[i] * tau[i]) - positions[i, a]
        if not q[2] > 0:
            return False
        image_xy[i, 0], image_xy[i, 1] = q[0] / q[2], q[1] / q[2]
        log_range[i] = 0.5 * np.log(q[0] * q[0] + q[1] * q[1] + q[2] * q[2])
    return True


@numba.njit(cache=True, nogil=True)
def _loss(z: float, code: int) -> tuple[float, float, float]:
    """rho(z), rho'(z) and rho''(z) of the loss ``code`` at z = (residual / loss_scale)^2."""
    if code == _SOFT_L1:
        root = np.sqrt(1.0 + z)
        return 2.0 * (root - 1.0), 1.0 / root, -0.5 / (root * (1.0 + z))
    if code == _HUBER:
        if z <= 1.0:
            return z, 1.0, 0.0
        root = np.sqrt(z)
        return 2.0 * root - 1.0, 1.0 / root, -0.5 / (root * z)
    if code == _CAUCHY:
        inverse = 1.0 / (1.0 + z)
        return np.log1p(z), inverse, -inverse * inverse
    return z, 1.0, 0.0


@numba.njit(cache=True, nogil=True)
def _add_residual(residual: float, row: np.ndarray, loss_scale_sq: float, loss: int, gradient: np.ndarray, hessian: np.ndarray) -> float:
    """Add one residual (its Jacobian ``row``) to the robust gradient and Hessian model, the loss
    folded in as scipy's least_squares folds it into the Jacobian (rows scaled by
    sqrt(rho' + 2 rho'' z), Triggs' correction); its cost."""
    z = residual * residual / loss_scale_sq
    rho, d_rho, d2_rho = _loss(z, loss)
    curvature = max(d_rho + 2.0 * d2_rho * z, _EPS)
    for a in range(7):
        gradient[a] += d_rho * residual * row[a]
        scaled = curvature * row[a]
        for b in range(a, 7):
            hessian[a, b] += scaled * row[b]
    return 0.5 * loss_scale_sq * rho


@numba.njit(cache=True, nogil=True)
def _linearise(params, tau, image_xy, log_range, gravity_term, to_camera, weights, range_weights, loss_scale_sq, loss, gradient, hessian) -> float:
    """Robust cost of ``params`` (p0, v0, size bias), with its gradient and Gauss-Newton Hessian
    written into ``gradient`` and ``hessian``; inf if the ball would be behind a camera.

    Per detection: two bearing residuals, d(q_xy / q_z)/dp0 = (camera x, y axis - image xy *
    z axis) / q_z, and a one-sided log-range one, d(log |q|)/dp0 = relative / |relative|^2 (a
    rotation keeps lengths); d/dv0 = tau d/dp0. Then the size bias's prior. ``weights``: the bearings' and the
    bias prior's; ``range_weights`` (N, 2): each range's when it reads closer / farther than the fit.
    """
    bearing_weight, bias_weight = weights[0], weights[1]
    gradient[:] = 0.0
    hessian[:] = 0.0
    row = np.zeros(7)
    relative = np.empty(3)
    cost = 0.0
    for i in range(tau.size):
        t = tau[i]
        for k in range(3):
            relative[k] = params[k] + params[3 + k] * t + gravity_term[i, k]
        axes = to_camera[i]
        qx = axes[0, 0] * relative[0] + axes[0, 1] * relative[1] + axes[0, 2] * relative[2]
        qy = axes[1, 0] * relative[0] + axes[1, 1] * relative[1] + axes[1, 2] * relative[2]
        qz = axes[2, 0] * relative[0] + axes[2, 1] * relative[1] + axes[2, 2] * relative[2]
        if not qz > 0.0:
            return np.inf
        x, y, scale = qx / qz, qy / qz, bearing_weight / qz
        row[6] = 0.0
        for k in range(3):
            row[k] = (axes[0, k] - x * axes[2, k]) * scale
            row[3 + k] = t * row[k]
        cost += _add_residual((x - image_xy[i, 0]) * bearing_weight, row, loss_scale_sq, loss, gradient, hessian)
        for k in range(3):
            row[k] = (axes[1, k] - y * axes[2, k]) * scale
            row[3 + k] = t * row[k]
        cost += _add_residual((y - image_xy[i, 1]) * bearing_weight, row, loss_scale_sq, loss, gradient, hessian)
        squared_range = relative[0] * relative[0] + relative[1] * relative[1] + relative[2] * relative[2]
        range_error = 0.5 * np.log(squared_range) + params[6] - log_range[i]
        range_weight = range_weights[i, 1] if range_error < 0.0 else range_weights[i, 0]  # one-sided: reads farther than the fit
        for k in range(3):
            row[k] = relative[k] * range_weight / squared_range
            row[3 + k] = t * row[k]
        row[6] = range_weight
        cost += _add_residual(range_error * range_weight, row, loss_scale_sq, loss, gradient, hessian)
    row[:6] = 0.0
    row[6] = bias_weight
    cost += _add_residual(params[6] * bias_weight, row, loss_scale_sq, loss, gradient, hessian)
    for a in range(7):
        for b in range(a):
            hessian[a, b] = hessian[b, a]
    return cost


@numba.njit("b1(f8[:, ::1], f8[:, ::1])", cache=True, nogil=True)
def _solve_in_place(matrix: np.ndarray, rhs: np.ndarray) -> bool:
    """Overwrite ``rhs`` (n, m) with matrix^-1 rhs by Gaussian elimination with partial pivoting
    (LAPACK's gesv, as np.linalg.solve and inv use it), destroying ``matrix`` (n, n); False if a
    pivot is exactly zero (singular, where numpy raises). Written out for the 7 x 7 systems:
    through LAPACK each solve copied its inputs, and np.linalg.inv after the solver took
    0.1 ms a refit in the frontend (its code cold in the caches), a few us on its own."""
    n, m = matrix.shape[0], rhs.shape[1]
    for k in range(n):
        pivot = k
        for r in range(k + 1, n):
            if abs(matrix[r, k]) > abs(matrix[pivot, k]):
                pivot = r
        if matrix[pivot, k] == 0.0:
            return False
        if pivot != k:
            for c in range(n):
                matrix[k, c], matrix[pivot, c] = matrix[pivot, c], matrix[k, c]
            for c in range(m):
                rhs[k, c], rhs[pivot, c] = rhs[pivot, c], rhs[k, c]
        for r in range(k + 1, n):
            factor = matrix[r, k] / matrix[k, k]
            for c in range(k + 1, n):
                matrix[r, c] -= factor * matrix[k, c]
            for c in range(m):
                rhs[r, c] -= factor * rhs[k, c]
    for k in range(n - 1, -1, -1):
        for c in range(m):
            total = rhs[k, c]
            for j in range(k + 1, n):
                total -= matrix[k, j] * rhs[j, c]
            rhs[k, c] = total / matrix[k, k]
    return True


# Compiled (or loaded from numba's cache) at import, not at a throw's first refit: 0.4-0.6 s here.
@numba.njit("b1(f8[:], f8[:], f8[:, :], f8[:], f8[:, :], f8[:, :, :], f8[:], f8[:, :], f8, i8, i8, f8, f8[:], f8[:, ::1])", cache=True, nogil=True)
def _minimise(start, tau, image_xy, log_range, gravity_term, to_camera, weights, range_weights, loss_scale_sq, loss, max_evaluations, step_tolerance_sq, params,
              inverse_hessian) -> bool:
    """Minimise the robust cost from ``start`` (7,): Gauss-Newton, damped (Levenberg-Marquardt)
    after a step that does not lower the cost, until the Newton decrement (the step left, in the
    fit's own sigmas) is negligible. Writes the parameters and the inverse of the Hessian model
    there into ``params`` and ``inverse_hessian``; False if the start puts the ball behind a
    camera or the normal equations are singular."""
    gradient, trial_gradient, hessian, trial_hessian = np.empty(7), np.empty(7), np.empty((7, 7)), np.empty((7, 7))
    step = np.empty((7, 1))
    params[:] = start
    cost = _linearise(params, tau, image_xy, log_range, gravity_term, to_camera, weights, range_weights, loss_scale_sq, loss, gradient, hessian)
    if cost == np.inf:
        return False
    damping = 0.0
    damped = np.empty((7, 7))
    for _ in range(max_evaluations - 1):
        damped[:] = hessian
        for a in range(7):
            damped[a, a] += damping * max(hessian[a, a], 1e-12)
            step[a, 0] = -gradient[a]
        if not _solve_in_place(damped, step):
            return False
        decrement = 0.0
        for a in range(7):
            decrement -= step[a, 0] * gradient[a]
        if damping == 0.0 and decrement < step_tolerance_sq:
            break
        trial = params + step[:, 0]
        trial_cost = _linearise(trial, tau, image_xy, log_range, gravity_term, to_camera, weights, range_weights, loss_scale_sq, loss, trial_gradient, trial_hessian)
        if trial_cost <= cost:
            cost = trial_cost
            params[:], gradient[:], hessian[:] = trial, trial_gradient, trial_hessian
            damping = damping * 0.1 if damping > 1e-6 else 0.0
        else:
            damping = max(1e-3, 10.0 * damping)
    inverse_hessian[:] = np.eye(7)
    return _solve_in_place(hessian, inverse_hessian)
