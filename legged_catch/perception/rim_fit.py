"""The ball's image circle fitted to the events of its rim: a size good to about 1 %, where the mask's extent
is good to a pixel.

The mask of a ball 10-15 px wide gives its size to a pixel, 5-8 % of the range, and a fragment of the
ball (a just-released ball, or one against a background of its own brightness) reads far. The events are
finer: a pixel fires when the rim crosses it, so the window's events near the ball trace the moving rim in
space and time. Seen in a virtual pinhole turned to the ball (where a sphere images as a circle), the
events lie on or inside the circle of centre ``c + v tau`` and radius ``r + rdot tau`` (``tau``: time
before the window's end): a sharp rim, the spinning ball's texture inside, and a few background events.
A mixture of the three (the rim a Gaussian across the circle, the inside uniform over the disc, the
background uniform over the gate) is fitted by expectation-maximisation, each maximisation a Gauss-Newton
step on the rim's weighted distances, with the rim's width annealed from a pixel down. The fit starts from
the throw's own track where it has one (the line through its detections of the window), which it needs: a
circle fitted from the detection alone often settles on the wrong rim (the probe on the fast tuning throws,
detections 4-8: size MAD 2.7 % from the detection, 0.9 % from the track, against 3.9 % for the mask;
docs/experiments/perception.md, session 20). The fit's covariance gives each range its own noise for the gravity
refit: its radius std ranks the detections by their true error (session 21).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numba
import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.depth import view_rotation


@dataclass(frozen=True)
class RimFitConfig:
    """Which events the fit takes, how it anneals, and when its circle replaces the mask's ball."""

    enabled: bool = True
    # Events within this many of the detected ball's radii (plus the margin) of its centre: a fragment of the
    # ball reads up to half again too far (docs/experiments/perception.md, session 19), i.e. too small.
    gate_radii: float = 2.0
    gate_margin_px: float = 6.0  # scaled with the camera (FrontendConfig.thresholds_at_focal_px)
    min_events: int = 30
    # The fit takes the events of the newest span_us of the window, at most max_events of those in its gate
    # (evenly spread over them): its cost is per event, and on the fast tuning throws 15 ms and 400 events
    # did as well as the whole window and 800 (docs/experiments/perception.md, session 20).
    span_us: int = 15_000
    max_events: int = 400
    # The rim's width (std, px) per expectation step: wide first, so that a start a pixel or two off still
    # finds the rim, then about the width of the events' pixel grid.
    rim_sigmas_px: tuple[float, ...] = (1.0, 0.6, 0.35, 0.35)
    gauss_newton_steps: int = 1  # per maximisation (fewer if the step is under a thousandth of a pixel)
    min_rim_weight: float = 0.05  # share of the events the fit puts on the rim; fewer: no rim found
    radius_ratio_range: tuple[float, float] = (0.7, 2.0)  # the fit's radius against the mask's (fragments read small)
    max_centre_shift_radii: float = 0.5  # the fit's centre from the mask's, plus centre_shift_margin_px
    centre_shift_margin_px: float = 2.0  # scaled with the camera
    # The range's noise for the gravity refit, per detection: the fit's own relative std of its radius times
    # range_sigma_scale, at least range_sigma_floor. None: the refit's fixed noise model for every detection.
    range_sigma_scale: float | None = 1.0
    range_sigma_floor: float = 0.005

    def scaled(self, pixels_per_pixel: float) -> "RimFitConfig":
        """The margins for a camera with ``pixels_per_pixel`` of its pixels per one of these (the rim's widths
        stay pixels: they are the events' pixel grid)."""
        return replace(self, gate_margin_px=self.gate_margin_px * pixels_per_pixel,
                       centre_shift_margin_px=self.centre_shift_margin_px * pixels_per_pixel)

    def __post_init__(self) -> None:
        for name in ("gate_radii", "gate_margin_px", "max_centre_shift_radii", "centre_shift_margin_px"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        if not self.rim_sigmas_px or not all(np.isfinite(s) and s > 0 for s in self.rim_sigmas_px):
            raise ValueError(f"rim_sigmas_px must be positive numbers, got {self.rim_sigmas_px}")
        low, high = self.radius_ratio_range
        if not 0 < low < 1 < high:
            raise ValueError(f"radius_ratio_range must satisfy 0 < low < 1 < high, got {self.radius_ratio_range}")
        if self.span_us <= 0 or self.max_events < self.min_events:
            raise ValueError(f"need span_us > 0 and max_events >= min_events, got {self.span_us}, {self.max_events} < {self.min_events}")
        if self.range_sigma_scale is not None and not (np.isfinite(self.range_sigma_scale) and self.range_sigma_scale > 0):
            raise ValueError(f"range_sigma_scale must be a positive number or None, got {self.range_sigma_scale}")
        if not (np.isfinite(self.range_sigma_floor) and self.range_sigma_floor > 0):
            raise ValueError(f"range_sigma_floor must be a positive number, got {self.range_sigma_floor}")
        if self.min_events < 6 or self.gauss_newton_steps < 1 or not 0 <= self.min_rim_weight < 1:
            raise ValueError(f"need min_events >= 6, gauss_newton_steps >= 1 and min_rim_weight in [0, 1), got "
                             f"{self.min_events}, {self.gauss_newton_steps}, {self.min_rim_weight}")


_SQRT_2PI = math.sqrt(2.0 * math.pi)


@numba.njit(cache=True, nogil=True, inline="always")
def _rim_distance(x: float, y: float, tau: float, q: np.ndarray, jacobian: np.ndarray) -> float:
    """The signed distance of the event at (x, y), ``tau`` from the circle ``q``, its gradient in ``jacobian``."""
    dx, dy = x - q[0] - q[2] * tau, y - q[1] - q[3] * tau
    d = max(math.sqrt(dx * dx + dy * dy), 1e-9)
    ux, uy = dx / d, dy / d
    jacobian[0], jacobian[1], jacobian[2], jacobian[3], jacobian[4], jacobian[5] = -ux, -uy, -ux * tau, -uy * tau, -1.0, -tau
    return d - q[4] - q[5] * tau


@numba.njit(cache=True, nogil=True, inline="always")
def _normal_equations(points: np.ndarray, tau: np.ndarray, q: np.ndarray, weight: np.ndarray, jacobian: np.ndarray, normal: np.ndarray,
                      gradient: np.ndarray) -> tuple[float, float]:
    """The weighted least squares of the events' rim distances from the circle ``q``: its normal matrix (damped by
    1e-9 of its trace) into ``normal``, its gradient into ``gradient``; returns the weighted sum of squared distances
    and the sum of the weights."""
    normal[:] = 0.0
    gradient[:] = 0.0
    squares = weights = 0.0
    for i in range(tau.size):
        e = _rim_distance(points[i, 0], points[i, 1], tau[i], q, jacobian)
        for a in range(6):
            weighted = weight[i] * jacobian[a]
            gradient[a] += weighted * e
            for b in range(a, 6):  # the upper triangle; mirrored below
                normal[a, b] += weighted * jacobian[b]
        squares += weight[i] * e * e
        weights += weight[i]
    for a in range(6):
        for b in range(a):
            normal[a, b] = normal[b, a]
    damping = 1e-9 * (np.trace(normal) + 1.0)
    for a in range(6):
        normal[a, a] += damping
    return squares, weights


@numba.njit("Tuple((f8[::1], f8, f8))(f8[:, ::1], f8[::1], f8[::1], f8, f8[::1], i8)", cache=True, nogil=True, error_model="numpy")
def fit_moving_circle(points: np.ndarray, tau: np.ndarray, initial: np.ndarray, gate_area: float, sigmas: np.ndarray,
                      gauss_newton_steps: int) -> tuple[np.ndarray, float, float]:
    """(cx, cy, vx, vy, r, rdot) of the circle ``|p - c - v tau| = r + rdot tau`` fitted to the events at
    ``points`` (N, 2) px and times ``tau`` (N,) (ms, <= 0), starting from ``initial``, the share of the
    events on its rim and the fit's own standard deviation of ``r`` (px; the weighted least squares'
    covariance at the last expectation's weights, scaled by their residual variance).
    Expectation-maximisation of the rim / inside / background mixture, one expectation per entry of ``sigmas``
    (the rim's std, px); ``gate_area`` (px^2) is the background's support. A rim model wider than the rim lets
    the texture just inside it pull the circle in: on an exact rim (events at the pixel centres the circle
    crosses) a final std of 0.35 px reads the radius 2-2.5 % small."""
    n = tau.size
    q = initial.copy()
    w_rim, w_inside, w_background = 0.4, 0.5, 0.1
    weight = np.empty(n)
    normal, gradient, jacobian = np.empty((6, 6)), np.empty(6), np.empty(6)
    for sigma in sigmas:
        rim_sum = inside_sum = background_sum = 0.0
        for i in range(n):  # expectation: each event's probability of being the rim's
            dx, dy = points[i, 0] - q[0] - q[2] * tau[i], points[i, 1] - q[1] - q[3] * tau[i]
            radius = max(q[4] + q[5] * tau[i], 1.0)
            e = math.sqrt(dx * dx + dy * dy) - radius
            p_rim = w_rim * math.exp(-0.5 * (e / sigma) ** 2) / (_SQRT_2PI * sigma * 2.0 * math.pi * radius)
            p_inside = w_inside / (math.pi * radius * radius) if e < 0 else 0.0
            p_background = w_background / gate_area
            total = p_rim + p_inside + p_background + 1e-300
            weight[i] = p_rim / total
            rim_sum += weight[i]
            inside_sum += p_inside / total
            background_sum += p_background / total
        w_rim, w_inside, w_background = rim_sum / n, inside_sum / n, background_sum / n
        for _ in range(gauss_newton_steps):  # maximisation: weighted least squares of the rim distances
            _normal_equations(points, tau, q, weight, jacobian, normal, gradient)
            step = np.linalg.solve(normal, -gradient)
            q += step
            if np.abs(step).max() < 1e-3:
                break
    squares, weights = _normal_equations(points, tau, q, weight, jacobian, normal, gradient)  # the covariance at the fitted circle
    unit = np.zeros(6)
    unit[4] = 1.0
    radius_variance = np.linalg.solve(normal, unit)[4] * squares / max(weights - 6.0, 1.0)
    return q, w_rim, math.sqrt(max(radius_variance, 0.0))


@numba.njit(cache=True, nogil=True, inline="always")
def _evenly_spread(i: int, n: int, m: int) -> int:
    """The i-th of m indices evenly spread over n (m <= n): ``np.linspace(0, n - 1, m).astype(int)[i]``."""
    return n - 1 if i == m - 1 else int(i * ((n - 1) / (m - 1)))


@numba.njit("void(i2[::1], i2[::1], i8[::1], i2[::1], i2[::1], i8[::1])", cache=True, nogil=True)
def _spread_evenly(x: np.ndarray, y: np.ndarray, t_us: np.ndarray, out_x: np.ndarray, out_y: np.ndarray, out_t: np.ndarray) -> None:
    """``out_*`` (m of them) = the events at the m indices evenly spread over ``x``, ``y``, ``t_us``."""
    n, m = t_us.size, out_t.size
    for i in range(m):
        k = _evenly_spread(i, n, m)
        out_x[i], out_y[i], out_t[i] = x[k], y[k], t_us[k]


@numba.njit("Tuple((f8[:, ::1], f8[::1]))(i2[::1], i2[::1], i8[::1], i8, f4[:, ::1], i8, f8[:, ::1], f8[:, ::1], f8, f8)",
            cache=True, nogil=True, error_model="numpy")
def events_in_view(x: np.ndarray, y: np.ndarray, t_us: np.ndarray, t_end_us: int, bearings: np.ndarray, sensor_width: int,
                   turn_to_end: np.ndarray, view: np.ndarray, focal_px: float, gate_px: float) -> tuple[np.ndarray, np.ndarray]:
    """The events' pixels (M, 2) in the virtual pinhole ``view`` (rows: its axes in the camera frame) and their
    times before ``t_end_us`` (M,) ms, for the events within ``gate_px`` of its centre: each event's bearing
    (``bearings``, per sensor pixel) turned into the end camera by its rotation vector (first order)."""
    n = t_us.size
    points, tau = np.empty((n, 2)), np.empty(n)
    m = 0
    for i in range(n):
        pixel = np.intp(y[i]) * sensor_width + np.intp(x[i])
        bx, by = np.float64(bearings[pixel, 0]), np.float64(bearings[pixel, 1])
        wx, wy, wz = turn_to_end[i, 0], turn_to_end[i, 1], turn_to_end[i, 2]
        rx, ry, rz = bx + (wy - wz * by), by + (wz * bx - wx), 1.0 + (wx * by - wy * bx)  # ray + w x ray
        vz = view[2, 0] * rx + view[2, 1] * ry + view[2, 2] * rz
        if vz <= 0.0:
            continue
        u = focal_px * (view[0, 0] * rx + view[0, 1] * ry + view[0, 2] * rz) / vz
        v = focal_px * (view[1, 0] * rx + view[1, 1] * ry + view[1, 2] * rz) / vz
        if u * u + v * v < gate_px * gate_px:
            points[m, 0], points[m, 1], tau[m] = u, v, (t_us[i] - t_end_us) * 1e-3
            m += 1
    return points[:m], tau[:m]


@numba.njit("Tuple((f8[::1], f8, b1))(f8[::1], i2[::1], i2[::1], i8[::1], f8[:, ::1], i8, i8[::1], f8[:, ::1], f4[:, ::1], i8, f8, f8, f8, "
            "f8[::1], i8, i8, i8, f8, f8, f8, f8, f8)", cache=True, nogil=True, error_model="numpy")
def refine_kernel(point: np.ndarray, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, turn_to_end: np.ndarray, t_end_us: int,
                  track_t_us: np.ndarray, track_camera: np.ndarray, bearings: np.ndarray, sensor_width: int, focal_px: float,
                  radius_px: float, gate_px: float, sigmas: np.ndarray, gauss_newton_steps: int, min_events: int, max_events: int,
                  min_rim_weight: float, ratio_low: float, ratio_high: float, max_shift_radii: float, shift_margin_px: float,
                  ) -> tuple[np.ndarray, float, bool]:
    """:meth:`RimFitter.refine` after the gate's size: the view, the events in it, the track's start, the fit and
    its checks in one compiled call (in numpy, some 40 small-array calls). Returns the bearing (unit) scaled to
    the fit's radius in pixels (the caller turns it into a range), the radius' own relative standard deviation
    and whether the fit passed."""
    view = np.empty((3, 3))
    view_rotation(point[0] / point[2], point[1] / point[2], view)  # the virtual camera turned to the ball
    result = np.zeros(3)
    points, tau = events_in_view(x, y, t_us, t_end_us, bearings, sensor_width, turn_to_end, view, focal_px, gate_px)
    n = tau.size
    if n < min_events:
        return result, 0.0, False
    if n > max_events:  # evenly spread over them
        for i in range(max_events):
            k = _evenly_spread(i, n, max_events)
            points[i, 0], points[i, 1], tau[i] = points[k, 0], points[k, 1], tau[k]
        points, tau = points[:max_events].copy(), tau[:max_events].copy()
    initial = np.zeros(6)
    initial[4] = radius_px
    m = track_t_us.size
    if m:  # the line through the track and this detection, in the view: least squares per axis
        times, track = np.empty(m + 1), np.empty((m + 1, 2))
        for j in range(m + 1):
            c = point if j == m else track_camera[j]
            vx = view[0, 0] * c[0] + view[0, 1] * c[1] + view[0, 2] * c[2]
            vy = view[1, 0] * c[0] + view[1, 1] * c[1] + view[1, 2] * c[2]
            vz = view[2, 0] * c[0] + view[2, 1] * c[1] + view[2, 2] * c[2]
            track[j, 0], track[j, 1] = focal_px * vx / vz, focal_px * vy / vz
            times[j] = 0.0 if j == m else (track_t_us[j] - t_end_us) * 1e-3
        mean_t, mean_x, mean_y = times.mean(), track[:, 0].mean(), track[:, 1].mean()
        spread = ((times - mean_t) ** 2).sum()
        vx = ((times - mean_t) * (track[:, 0] - mean_x)).sum() / spread if spread > 0 else 0.0
        vy = ((times - mean_t) * (track[:, 1] - mean_y)).sum() / spread if spread > 0 else 0.0
        initial[0], initial[1], initial[2], initial[3] = mean_x - vx * mean_t, mean_y - vy * mean_t, vx, vy
    q, rim_weight, radius_sigma = fit_moving_circle(points, tau, initial, math.pi * gate_px * gate_px, sigmas, gauss_newton_steps)
    finite = True
    for k in range(6):
        finite &= np.isfinite(q[k])
    if not (finite and rim_weight >= min_rim_weight and ratio_low < q[4] / radius_px < ratio_high
            and math.hypot(q[0], q[1]) < max_shift_radii * radius_px + shift_margin_px):
        return result, 0.0, False
    ray = np.array([q[0] / focal_px, q[1] / focal_px, 1.0])
    for a in range(3):
        result[a] = view[0, a] * ray[0] + view[1, a] * ray[1] + view[2, a] * ray[2]
    result *= q[4] / math.sqrt((result * result).sum())
    return result, radius_sigma / q[4], True


class RimFitter:
    """Refines a detected ball (camera frame) by the circle of its rim's events (see the module docstring)."""

    def __init__(self, camera: CameraModel, diameter_m: float, config: RimFitConfig) -> None:
        self.camera, self.radius_m, self.config = camera, 0.5 * diameter_m, config
        self._bearings = camera.normalised_lookup  # (height * width, 2) undistorted normalised bearing per sensor pixel
        self._sigmas = np.asarray(config.rim_sigmas_px, dtype=np.float64)
        self.n_refined = self.n_kept = 0  # detections refined / left as the mask gave them, since the start
        # Every stride-th event is looked at when the box's events are gathered: chosen from the last gather so
        # that about twice max_events are found (a busy sensor puts thousands in the box; scanning them all
        # was most of the fit's cost at 24 Mev/s).
        self.stride = 1

    def sensor_gate(self, point_camera: np.ndarray) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1), end exclusive, of the sensor pixels whose events the fit of ``point_camera`` may take."""
        centre = self.camera.distort_point(point_camera[0] / point_camera[2], point_camera[1] / point_camera[2])
        reach = self._gate_px(self._radius_px(float(np.linalg.norm(point_camera)))) + 4.0  # + the lens distortion across the gate
        return (int(math.floor(centre[0] - reach)), int(math.floor(centre[1] - reach)),
                int(math.ceil(centre[0] + reach)) + 1, int(math.ceil(centre[1] + reach)) + 1)

    def thinned(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """At most twice ``max_events`` of the sensor box's events, evenly spread over them (the gate, a
        circle in the box, keeps about 3/4 of them): their turn and bearing are then taken for those only.
        Sets the next gather's :attr:`stride` from how many there were."""
        limit = 2 * self.config.max_events
        self.stride = max(1, self.stride * t_us.size // limit)
        if t_us.size <= limit:
            return x, y, t_us
        kept = np.empty(limit, np.int16), np.empty(limit, np.int16), np.empty(limit, np.int64)
        _spread_evenly(np.ascontiguousarray(x, np.int16), np.ascontiguousarray(y, np.int16), np.ascontiguousarray(t_us, np.int64), *kept)
        return kept

    def _radius_px(self, range_m: float) -> float:
        return self.camera.focal_length * math.tan(math.asin(min(self.radius_m / range_m, 0.99)))

    def _gate_px(self, radius_px: float) -> float:
        return self.config.gate_radii * radius_px + self.config.gate_margin_px

    def refine(self, point_camera: np.ndarray, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, turn_to_end: np.ndarray,
               t_end_us: int, track_t_us: np.ndarray, track_camera: np.ndarray) -> tuple[np.ndarray, float]:
        """The ball's centre (camera frame at ``t_end_us``) from the rim of the events (sensor pixels ``x``,
        ``y`` at ``t_us``, turned into the end camera by the rotation vectors ``turn_to_end`` (N, 3), to
        first order) near ``point_camera``, the mask's ball, and its range's relative standard deviation for the
        gravity refit; ``point_camera`` itself and NaN (the refit's own noise model) when no rim is found.
        ``track_t_us``, ``track_camera`` (M, 3): the throw's detections of the window, in this camera."""
        config, f = self.config, self.camera.focal_length
        radius = self._radius_px(float(np.linalg.norm(point_camera)))
        scaled_ray, relative_sigma, refined = refine_kernel(
            np.asarray(point_camera, np.float64), np.ascontiguousarray(x, np.int16), np.ascontiguousarray(y, np.int16),
            np.ascontiguousarray(t_us, np.int64), np.ascontiguousarray(turn_to_end, np.float64), int(t_end_us),
            np.ascontiguousarray(track_t_us, np.int64), np.ascontiguousarray(track_camera, np.float64), self._bearings, self.camera.width, f,
            radius, self._gate_px(radius), self._sigmas, config.gauss_newton_steps, config.min_events,
            config.max_events, config.min_rim_weight, *config.radius_ratio_range, config.max_centre_shift_radii, config.centre_shift_margin_px)
        if not refined:
            self.n_kept += 1
            return point_camera, math.nan
        self.n_refined += 1
        radius_fit = math.sqrt(scaled_ray @ scaled_ray)
        range_sigma = math.nan if config.range_sigma_scale is None else max(config.range_sigma_scale * relative_sigma, config.range_sigma_floor)
        return scaled_ray / radius_fit * (self.radius_m / math.sin(math.atan(radius_fit / f))), range_sigma
