"""The bearing refit finds a lob's impact point when every size-based range is biased, and
exact bearings with gravity alone fix the whole parabola (its metric scale included); its
compiled solver lands where scipy.optimize.least_squares does on the same objective."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import least_squares

from legged_catch.perception.ballistic_fit import MASK_RANGE_NOISE, BallisticFitConfig, fit_ballistic
from legged_catch.perception.impact import impact_point
from legged_catch.perception.trajectory import GRAVITY_WORLD_M_S2, Trajectory, least_squares_parabola

GRAVITY = np.asarray(GRAVITY_WORLD_M_S2)
FOCAL_PX = 593.0
# A 6 m/s lob released 4 m in front of the robot, seen for 0.3 s by its swaying front camera.
P0 = np.array([4.0, 0.2, 1.0])
V0 = np.array([-5.5, -0.2, 2.5])
# The noise model of ranges from the mask's extent alone (the rim fit off), whose shared bias this tests.
MASK_RANGES = BallisticFitConfig(**MASK_RANGE_NOISE)
CAMERA_LOOKING_ALONG_X = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # z forward, y down


def _lob(depth_bias=0.08, n=30, bearing_noise_px=0.0, seed=0):
    """Times, size-based points (range scaled by 1 + depth_bias along exact bearings), rotations, camera centres."""
    tau = np.arange(n) * 0.01
    truth = P0 + V0 * tau[:, None] + 0.5 * GRAVITY * tau[:, None] ** 2
    cameras = np.array([0.4, 0.0, 0.5]) + np.column_stack([0.02 * np.sin(20 * tau), 0.01 * np.sin(9 * tau), 0.01 * np.cos(15 * tau)])
    rotations = np.repeat(CAMERA_LOOKING_ALONG_X[None], n, axis=0)
    rays = truth - cameras
    if bearing_noise_px:
        rng = np.random.default_rng(seed)
        sideways = rng.normal(scale=bearing_noise_px / FOCAL_PX, size=(n, 2))
        rays = rays + np.linalg.norm(rays, axis=1, keepdims=True) * (sideways @ CAMERA_LOOKING_ALONG_X[:, :2].T)
    points = cameras + rays * (1.0 + depth_bias)
    return tau, points, rotations, cameras


def _impact_error(p0, v0):
    base = np.eye(4)
    found, _ = impact_point(Trajectory(p0, v0, 0), base)
    truth, _ = impact_point(Trajectory(P0, V0, 0), base)
    return float(np.linalg.norm(found - truth))


@pytest.mark.parametrize("depth_bias", [0.08, 1 / 1.08 - 1])  # ranges 8 % too far; sizes 8 % too large
def test_bearing_fit_finds_the_impact_that_a_biased_size_misses(depth_bias):
    tau, points, rotations, cameras = _lob(depth_bias=depth_bias)
    size_only = least_squares_parabola(tau, points, GRAVITY)
    fitted = fit_ballistic(tau, points, rotations, cameras, size_only, FOCAL_PX, MASK_RANGES)
    assert fitted is not None
    assert _impact_error(*size_only) > 0.1
    assert _impact_error(fitted.p0, fitted.v0) < 0.03


def test_exact_bearings_and_gravity_alone_fix_the_whole_parabola():
    # Without a prior on the size bias, the scale comes from gravity (the drop over 0.3 s).
    tau, points, rotations, cameras = _lob(depth_bias=0.08)
    size_only = least_squares_parabola(tau, points, GRAVITY)
    p0, v0, _ = fit_ballistic(tau, points, rotations, cameras, size_only, FOCAL_PX, BallisticFitConfig(depth_bias_sigma=100.0))
    np.testing.assert_allclose(p0, P0, atol=1e-3)
    np.testing.assert_allclose(v0, V0, atol=1e-3)


def test_gravity_fit_tolerates_pixel_noise_and_an_outlier():
    tau, points, rotations, cameras = _lob(depth_bias=0.08, bearing_noise_px=1.0, seed=1)
    points[12] += [0.0, 0.4, 0.3]  # a wrong box: 0.5 m (about 9 deg) off the arc
    size_only = least_squares_parabola(tau, points, GRAVITY)
    fitted = fit_ballistic(tau, points, rotations, cameras, size_only, FOCAL_PX, MASK_RANGES)
    assert fitted is not None and _impact_error(fitted.p0, fitted.v0) < 0.05


def test_each_range_is_weighed_by_its_own_sigma():
    """A range that says it is poor (a large own sigma) barely moves the fit; NaN means the config's noise."""
    tau, points, rotations, cameras = _lob(depth_bias=0.0, n=8)
    points[2] = cameras[2] + (points[2] - cameras[2]) * 1.3  # one range 30 % far
    start = least_squares_parabola(tau, points, GRAVITY)
    config = BallisticFitConfig()
    trusting = fit_ballistic(tau, points, rotations, cameras, start, FOCAL_PX, config, GRAVITY, np.full(8, 0.005))
    doubting = fit_ballistic(tau, points, rotations, cameras, start, FOCAL_PX, config, GRAVITY, np.r_[np.full(2, 0.005), 1.0, np.full(5, 0.005)])
    assert _impact_error(doubting.p0, doubting.v0) < 0.5 * _impact_error(trusting.p0, trusting.v0)
    unknown = fit_ballistic(tau, points, rotations, cameras, start, FOCAL_PX, config, GRAVITY, np.full(8, np.nan))
    default = fit_ballistic(tau, points, rotations, cameras, start, FOCAL_PX, config, GRAVITY)
    np.testing.assert_array_equal(unknown.p0, default.p0)
    np.testing.assert_array_equal(unknown.covariance, default.covariance)
    # A tighter own sigma than the config's gives the fit a tighter covariance.
    assert np.trace(trusting.covariance) < np.trace(default.covariance)


def test_range_sigma_of_the_wrong_shape_or_sign_is_refused():
    tau, points, rotations, cameras = _lob(n=6)
    with pytest.raises(ValueError, match="range_sigma must be"):
        fit_ballistic(tau, points, rotations, cameras, (P0, V0), FOCAL_PX, BallisticFitConfig(), GRAVITY, np.full(5, 0.01))
    with pytest.raises(ValueError, match="range_sigma must be positive"):
        fit_ballistic(tau, points, rotations, cameras, (P0, V0), FOCAL_PX, BallisticFitConfig(), GRAVITY, np.r_[np.full(5, 0.01), 0.0])


def test_too_few_detections_give_none():
    tau, points, rotations, cameras = _lob(n=30)
    initial = (P0, V0)
    assert fit_ballistic(tau[:2], points[:2], rotations[:2], cameras[:2], initial, FOCAL_PX, BallisticFitConfig()) is None
    repeated = np.array([0.0, 0.0, 0.01, 0.01])  # four detections, two times
    assert fit_ballistic(repeated, points[:4], rotations[:4], cameras[:4], initial, FOCAL_PX, BallisticFitConfig()) is None


def test_detection_behind_its_camera_gives_none():
    tau, points, rotations, cameras = _lob(n=10)
    points[3] = cameras[3] - [1.0, 0.0, 0.0]
    assert fit_ballistic(tau, points, rotations, cameras, (P0, V0), FOCAL_PX, BallisticFitConfig()) is None


@pytest.mark.parametrize("broken", ["points", "camera positions", "initial guess"])
def test_nan_input_is_named(broken):
    tau, points, rotations, cameras = _lob(n=10)
    initial = [P0.copy(), V0.copy()]
    {"points": points, "camera positions": cameras, "initial guess": initial[1]}[broken][1] = np.nan
    with pytest.raises(ValueError, match=broken):
        fit_ballistic(tau, points, rotations, cameras, tuple(initial), FOCAL_PX, BallisticFitConfig())


def test_wrong_shapes_are_refused():
    tau, points, rotations, cameras = _lob(n=10)
    with pytest.raises(ValueError, match="camera positions"):
        fit_ballistic(tau, points, rotations, cameras[:, :2], (P0, V0), FOCAL_PX, BallisticFitConfig())
    with pytest.raises(ValueError, match="initial guess"):
        fit_ballistic(tau, points, rotations, cameras, (P0, V0[:2]), FOCAL_PX, BallisticFitConfig())


@pytest.mark.parametrize("field, value", [("bearing_sigma_px", 0.0), ("depth_bias_sigma", float("nan")), ("loss", "l2"), ("max_evaluations", 0), ("step_tolerance", 0.0)])
def test_bad_config_is_refused(field, value):
    with pytest.raises(ValueError, match=field):
        BallisticFitConfig(**{field: value})


def test_bad_focal_length_is_refused():
    tau, points, rotations, cameras = _lob(n=10)
    with pytest.raises(ValueError, match="focal_px"):
        fit_ballistic(tau, points, rotations, cameras, (P0, V0), -1.0, BallisticFitConfig())


def _scipy_refit(tau, points, rotations, cameras, initial, config):
    """The same objective handed to scipy.optimize.least_squares ('trf', numerical Jacobian): the reference."""
    observed = np.einsum("nji,nj->ni", rotations, points - cameras)
    image_xy, log_range = observed[:, :2] / observed[:, 2:], 0.5 * np.log((observed**2).sum(axis=1))

    def residuals(x):
        q = np.einsum("nji,nj->ni", rotations, x[:3] + x[3:6] * tau[:, None] + 0.5 * GRAVITY * tau[:, None] ** 2 - cameras)
        range_error = 0.5 * np.log((q**2).sum(axis=1)) + x[6] - log_range
        range_weight = np.where(range_error < 0, 1 / config.depth_far_sigma, 1 / config.depth_noise_sigma)
        bearing = (q[:, :2] / q[:, 2:] - image_xy) * FOCAL_PX / config.bearing_sigma_px
        return np.concatenate([bearing.ravel(), range_error * range_weight, [x[6] / config.depth_bias_sigma]])

    tight = dict(xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=1000)
    result = least_squares(residuals, np.append(np.concatenate(initial), 0.0), jac="3-point", loss=config.loss, f_scale=config.loss_scale, x_scale="jac", **tight)
    return result.x[:3], result.x[3:6], np.linalg.pinv(result.jac.T @ result.jac)[:6, :6]


@pytest.mark.parametrize("loss", ["linear", "soft_l1", "huber", "cauchy"])
def test_the_compiled_solver_finds_scipys_optimum_and_covariance(loss):
    tau, points, rotations, cameras = _lob(depth_bias=0.08, bearing_noise_px=1.0, seed=1)
    points[12] += [0.0, 0.4, 0.3]  # an outlier, so that the loss matters
    size_only = least_squares_parabola(tau, points, GRAVITY)
    config = replace(MASK_RANGES, loss=loss)
    fitted = fit_ballistic(tau, points, rotations, cameras, size_only, FOCAL_PX, config)
    p0, v0, covariance = _scipy_refit(tau, points, rotations, cameras, size_only, config)
    np.testing.assert_allclose(fitted.p0, p0, atol=1e-5)
    np.testing.assert_allclose(fitted.v0, v0, atol=1e-5)
    np.testing.assert_allclose(fitted.covariance, covariance, rtol=1e-4, atol=1e-6 * np.abs(covariance).max())


def test_one_evaluation_keeps_the_start_with_its_covariance():
    tau, points, rotations, cameras = _lob(depth_bias=0.08)
    size_only = least_squares_parabola(tau, points, GRAVITY)
    fitted = fit_ballistic(tau, points, rotations, cameras, size_only, FOCAL_PX, BallisticFitConfig(max_evaluations=1))
    np.testing.assert_array_equal(fitted.p0, size_only[0])
    np.testing.assert_array_equal(fitted.v0, size_only[1])
    assert np.all(np.linalg.eigvalsh(fitted.covariance) > 0)


def test_a_start_behind_a_camera_gives_none():
    tau, points, rotations, cameras = _lob(n=10)
    behind = cameras[0] - [3.0, 0.0, 0.0]
    assert fit_ballistic(tau, points, rotations, cameras, (behind, np.zeros(3)), FOCAL_PX, BallisticFitConfig()) is None
