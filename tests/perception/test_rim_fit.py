"""The ball's circle from its rim's events: the mixture fit, and the refinement of a detected ball."""

import math

import numpy as np
import pytest

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.rim_fit import RimFitConfig, RimFitter, fit_moving_circle

CAMERA = CameraModel(640, 480, 590.0, 590.0, 320.0, 240.0)
DIAMETER = 0.10
CONFIG = RimFitConfig()
SIGMAS = np.asarray(CONFIG.rim_sigmas_px)


def mixture_events(rng, truth, n_rim=600, n_inside=600, n_background=60, gate=20.0, rim_noise_px=0.2):
    """Events of a moving circle (cx, cy, vx, vy, r, rdot; px and ms) over 35 ms: its rim (with noise), its
    inside (the ball's texture) and the background of the gate."""
    cx, cy, vx, vy, r, rdot = truth
    tau = rng.uniform(-35.0, 0.0, n_rim + n_inside)
    angle = rng.uniform(0.0, 2.0 * np.pi, tau.size)
    radius = r + rdot * tau
    distance = np.r_[radius[:n_rim] + rng.normal(0.0, rim_noise_px, n_rim), radius[n_rim:] * np.sqrt(rng.uniform(0.0, 1.0, n_inside))]
    points = np.column_stack([cx + vx * tau + distance * np.cos(angle), cy + vy * tau + distance * np.sin(angle)])
    background = rng.uniform(-gate, gate, (n_background, 2))
    return np.vstack([points, background]), np.r_[tau, rng.uniform(-35.0, 0.0, n_background)]


def test_mixture_fit_finds_the_rim_inside_texture_and_background():
    rng = np.random.default_rng(0)
    truth = np.array([0.6, -0.4, 0.08, -0.05, 7.0, 0.03])
    points, tau = mixture_events(rng, truth)
    start = np.array([0.0, 0.0, 0.0, 0.0, 6.3, 0.0])  # the mask's ball: a pixel off, its size 10 % small
    q, rim_weight, _ = fit_moving_circle(points, tau, start, math.pi * 20.0**2, SIGMAS, CONFIG.gauss_newton_steps)
    assert abs(q[4] / truth[4] - 1) < 0.01
    assert np.hypot(*(q[:2] - truth[:2])) < 0.1
    assert np.hypot(*(q[2:4] - truth[2:4])) < 0.01
    assert 0.3 < rim_weight < 0.6  # 600 of 1260 events are the rim's


def test_the_fits_own_radius_sigma_follows_the_rims_noise_and_event_count():
    """The refit weighs each range by this std: it must grow with the rim's scatter and shrink with more rim events,
    and lie near the spread of the radius over independent draws."""
    truth = np.array([0.0, 0.0, 0.05, 0.0, 7.0, 0.02])
    start = np.array([0.0, 0.0, 0.05, 0.0, 7.0, 0.0])

    def fits(seed, **kwargs):
        rng = np.random.default_rng(seed)
        draws = [fit_moving_circle(*mixture_events(rng, truth, **kwargs), start, math.pi * 20.0**2, SIGMAS, 1) for _ in range(30)]
        return np.array([q[4] for q, _, _ in draws]), np.array([sigma for _, _, sigma in draws])

    radius_sharp, sigma_sharp = fits(3, rim_noise_px=0.1)
    radius_blurred, sigma_blurred = fits(3, rim_noise_px=0.4)
    _, sigma_few = fits(3, rim_noise_px=0.1, n_rim=150, n_inside=150)
    assert np.median(sigma_blurred) > 1.5 * np.median(sigma_sharp)
    assert np.median(sigma_few) > 1.5 * np.median(sigma_sharp)
    for radius, sigma in ((radius_sharp, sigma_sharp), (radius_blurred, sigma_blurred)):
        assert 0.5 < radius.std() / np.median(sigma) < 2.0


def test_a_plain_least_squares_circle_would_read_the_texture_as_a_smaller_ball():
    """Why the mixture: the mean distance of all events from the centre is well inside the rim."""
    rng = np.random.default_rng(1)
    truth = np.array([0.0, 0.0, 0.0, 0.0, 7.0, 0.0])
    points, _ = mixture_events(rng, truth, n_background=0)
    assert np.hypot(*points.T).mean() < 0.85 * truth[4]


def render_ball_events(rng, centre_px, velocity_px_ms, radius_px, radius_rate_px_ms, t_end_us, window_us=35_000, texture_events=800):
    """Sensor events (x, y, t) of a disc moving over pixel centres: one event whenever the rim crosses a
    pixel centre (sampled every 0.1 ms), plus texture events at pixels inside the disc."""
    times = np.arange(t_end_us - window_us, t_end_us + 1, 100)
    tau = (times - t_end_us) * 1e-3
    v, u = np.mgrid[0 : CAMERA.height, 0 : CAMERA.width]
    x0, y0 = int(centre_px[0]) - 30, int(centre_px[1]) - 30
    u, v = u[y0 : y0 + 60, x0 : x0 + 60], v[y0 : y0 + 60, x0 : x0 + 60]
    events = []
    inside_before = None
    for t, s in zip(times, tau):
        cx, cy = centre_px[0] + velocity_px_ms[0] * s, centre_px[1] + velocity_px_ms[1] * s
        inside = (u - cx) ** 2 + (v - cy) ** 2 < (radius_px + radius_rate_px_ms * s) ** 2
        if inside_before is not None:
            for row, column in zip(*np.nonzero(inside != inside_before)):
                events.append((u[row, column], v[row, column], t))
            covered = np.argwhere(inside)
            for row, column in covered[rng.integers(0, len(covered), texture_events // len(times) + 1)]:
                events.append((u[row, column], v[row, column], t))
        inside_before = inside
    x, y, t = (np.array(column) for column in zip(*events))
    return x.astype(np.int16), y.astype(np.int16), t.astype(np.int64)


def test_refine_recovers_the_range_of_a_ball_the_mask_read_8_percent_far():
    """On an exact rim the 0.35 px rim model reads the radius a little small (range +2.0-2.5 % on three seeds):
    the bound is 3 %, against the mask's 8 %."""
    rng = np.random.default_rng(2)
    ball = np.array([0.3, -0.1, 4.0])  # camera frame, m
    true_range = float(np.linalg.norm(ball))
    radius_px = CAMERA.focal_length * math.tan(math.asin(0.5 * DIAMETER / true_range))
    centre = CAMERA.K @ (ball / ball[2])
    t_end = 100_000
    x, y, t = render_ball_events(rng, centre[:2], (0.15, 0.05), radius_px, 0.02, t_end)
    fitter = RimFitter(CAMERA, DIAMETER, RimFitConfig())
    detected = ball / true_range * (1.08 * true_range) + np.array([0.002, 0.0, 0.0])  # 8 % far, about 0.3 px aside
    x0, y0, x1, y1 = fitter.sensor_gate(detected)
    inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    refined, range_sigma = fitter.refine(detected, x[inside], y[inside], t[inside], np.zeros((inside.sum(), 3)), t_end, np.empty(0, np.int64), np.empty((0, 3)))
    assert fitter.n_refined == 1
    assert abs(np.linalg.norm(refined) / true_range - 1) < 0.03
    assert RimFitConfig().range_sigma_floor <= range_sigma < 0.03  # its own noise: a per cent or so, not the mask's 4 %
    bearing_error_px = CAMERA.focal_length * np.linalg.norm(refined / np.linalg.norm(refined) - ball / true_range)
    assert bearing_error_px < 0.5


def test_refine_keeps_the_mask_ball_without_enough_events():
    fitter = RimFitter(CAMERA, DIAMETER, RimFitConfig())
    point = np.array([0.0, 0.0, 3.0])
    few = np.full(5, 320, np.int16)
    kept, range_sigma = fitter.refine(point, few, few - 80, np.arange(5, dtype=np.int64) * 1000, np.zeros((5, 3)), 5000, np.empty(0, np.int64), np.empty((0, 3)))
    assert kept is point and fitter.n_kept == 1
    assert math.isnan(range_sigma)  # the refit's own noise model then


@pytest.mark.parametrize("bad, message", [
    (dict(gate_radii=0.0), "gate_radii"),
    (dict(rim_sigmas_px=()), "rim_sigmas_px"),
    (dict(rim_sigmas_px=(1.0, float("nan"))), "rim_sigmas_px"),
    (dict(radius_ratio_range=(1.2, 1.4)), "radius_ratio_range"),
    (dict(min_events=2), "min_events"),
    (dict(range_sigma_scale=0.0), "range_sigma_scale"),
    (dict(range_sigma_floor=float("nan")), "range_sigma_floor"),
])
def test_config_refuses_bad_values(bad, message):
    with pytest.raises(ValueError, match=message):
        RimFitConfig(**bad)


def test_margins_scale_with_the_lens_and_the_rim_widths_do_not():
    scaled = RimFitConfig().scaled(0.5)
    assert scaled.gate_margin_px == 3.0 and scaled.centre_shift_margin_px == 1.0
    assert scaled.rim_sigmas_px == RimFitConfig().rim_sigmas_px


def test_thinning_keeps_twice_max_events_spread_over_time_and_sets_the_next_stride():
    fitter = RimFitter(CAMERA, DIAMETER, RimFitConfig(max_events=100))
    t = np.arange(5000, dtype=np.int64)
    x = y = np.zeros(5000, np.int16)
    _, _, kept = fitter.thinned(x, y, t)
    assert kept.size == 200 and kept[0] == 0 and kept[-1] == 4999
    rng = np.random.default_rng(2)
    xs, ys, ts = rng.integers(0, 640, 5003).astype(np.int16), rng.integers(0, 480, 5003).astype(np.int16), np.sort(rng.integers(0, 10**6, 5003))
    keep = np.linspace(0, 5002, 200).astype(np.intp)  # the indices evenly spread, as numpy spreads them
    for got, want in zip(RimFitter(CAMERA, DIAMETER, RimFitConfig(max_events=100)).thinned(xs, ys, ts), (xs[keep], ys[keep], ts[keep])):
        np.testing.assert_array_equal(got, want)
    assert fitter.stride == 25  # the next gather looks at every 25th event: about 200 again
    fitter.thinned(x[:40], y[:40], t[:40])  # 40 found at that stride: about 1000 in the box
    assert fitter.stride == 5
    fitter.thinned(x[:5], y[:5], t[:5])  # a quiet box: back to every event
    assert fitter.stride == 1
