"""RANSAC recovers the parabola from noisy detections with 30 % outliers."""

import cv2
import numpy as np
import pytest

from legged_catch.perception.trajectory import (
    GRAVITY_WORLD_M_S2,
    RansacConfig,
    Trajectory,
    fit_trajectory,
    least_squares_parabola,
    pair_distances,
    required_iterations,
)

P0 = np.array([4.0, 0.3, 1.2])
V0 = np.array([-9.0, -0.4, 2.5])


def _camera_rotations(n):
    """Camera looking along world +x (z forward, y down), as on the robot."""
    r_wc = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    return np.repeat(r_wc[None], n, axis=0)


def _noisy_throw(seed, n=40, outlier_fraction=0.3):
    rng = np.random.default_rng(seed)
    t_us = np.arange(n) * 5_000 + 1_000_000
    truth = Trajectory(P0, V0, int(t_us[0])).position(t_us)
    rotations = _camera_rotations(n)
    # Depth (camera z = world x here) is noisier than the image directions, as in the paper.
    noise = rng.normal(size=(n, 3)) * [0.06, 0.02, 0.02]
    points = truth + noise
    outliers = rng.choice(n, size=int(outlier_fraction * n), replace=False)
    points[outliers] += rng.uniform(-2.0, 2.0, size=(outliers.size, 3))
    return t_us, points, rotations, outliers


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ransac_recovers_p0_v0_with_outliers(seed):
    t_us, points, rotations, outliers = _noisy_throw(seed)
    trajectory, inliers = fit_trajectory(t_us, points, rotations, RansacConfig(), np.random.default_rng(seed))
    assert trajectory is not None and trajectory.t0_us == t_us[0]
    np.testing.assert_allclose(trajectory.p0, P0, atol=0.08)
    np.testing.assert_allclose(trajectory.v0, V0, atol=0.5)
    # Gross outliers (metres off) are rejected.
    big = outliers[np.linalg.norm(points[outliers] - Trajectory(P0, V0, int(t_us[0])).position(t_us[outliers]), axis=1) > 0.8]
    assert not inliers[big].any()
    assert inliers.sum() >= 0.6 * len(t_us)


def test_refit_is_least_squares_on_the_best_inlier_set():
    t_us, points, rotations, _ = _noisy_throw(3)
    trajectory, inliers = fit_trajectory(t_us, points, rotations, RansacConfig(), np.random.default_rng(3))
    tau = (t_us - t_us[0]) * 1e-6
    p0, v0 = least_squares_parabola(tau[inliers], points[inliers], np.asarray(GRAVITY_WORLD_M_S2))
    np.testing.assert_allclose(trajectory.p0, p0)
    np.testing.assert_allclose(trajectory.v0, v0)


def test_least_squares_is_exact_on_clean_points():
    tau = np.linspace(0.0, 0.3, 7)
    points = Trajectory(P0, V0, 0).position(tau * 1e6)
    p0, v0 = least_squares_parabola(tau, points, np.asarray(GRAVITY_WORLD_M_S2))
    np.testing.assert_allclose(p0, P0, atol=1e-9)
    np.testing.assert_allclose(v0, V0, atol=1e-9)


def test_inlier_metric_weights_camera_depth_less():
    config = RansacConfig(sigma_z2=5.0)  # the paper's depth variance
    rotation = cv2.Rodrigues(np.array([0.2, -0.5, 0.3]))[0]
    along_z = rotation @ np.array([0.0, 0.0, 1.0])  # camera optical axis in the world
    along_x = rotation @ np.array([1.0, 0.0, 0.0])
    tau = np.array([0.0, 0.1, 0.2, 0.3])
    gravity = np.asarray(GRAVITY_WORLD_M_S2)
    points = Trajectory(P0, V0, 0).position(tau * 1e6) + np.stack([0 * along_z, 0 * along_z, 0.5 * along_z, 0.5 * along_x])
    # The parabola through points 0 and 1 is the true one: points 2 and 3 lie 0.5 m off it.
    distances = pair_distances(tau, points, np.repeat(rotation[None], 4, axis=0), np.array([0]), np.array([1]), gravity, config.inverse_variances)
    np.testing.assert_allclose(distances[0], [0.0, 0.0, 0.5 / np.sqrt(5.0), 0.5], atol=1e-12)


def test_pair_distances_are_the_metric_of_the_residuals_from_each_pair_parabola():
    t_us, points, rotations, _ = _noisy_throw(4, n=12)
    tau, gravity, config = (t_us - t_us[0]) * 1e-6, np.asarray(GRAVITY_WORLD_M_S2), RansacConfig()
    i, j = np.array([0, 3, 11]), np.array([5, 2, 7])
    distances = pair_distances(tau, points, rotations, i, j, gravity, config.inverse_variances)
    for h in range(i.size):  # the parabola through two points, then Lambda of each residual
        v0 = (points[j[h]] - points[i[h]] - 0.5 * gravity * (tau[j[h]] ** 2 - tau[i[h]] ** 2)) / (tau[j[h]] - tau[i[h]])
        p0 = points[i[h]] - v0 * tau[i[h]] - 0.5 * gravity * tau[i[h]] ** 2
        residuals = points - Trajectory(p0, v0, 0).position(tau * 1e6, gravity)
        in_camera = np.einsum("nji,nj->ni", rotations, residuals)
        np.testing.assert_allclose(distances[h], np.sqrt((in_camera**2 * config.inverse_variances).sum(axis=1)), rtol=1e-9, atol=1e-12)
    assert distances[0, 0] < 1e-12 and distances[0, 5] < 1e-12  # the pair lies on its parabola


def test_adaptive_iteration_count():
    assert required_iterations(1.0, 0.99, 100) == 1
    assert required_iterations(0.0, 0.99, 100) == 100
    # 70 % inliers: pairs are clean with p = 0.49 -> log(0.01) / log(0.51) = 6.8 -> 7.
    assert required_iterations(0.7, 0.99, 100) == 7
    assert required_iterations(0.1, 0.99, 100) == 100


def test_too_few_points_give_no_trajectory():
    rotations = _camera_rotations(2)
    trajectory, _ = fit_trajectory(np.array([5, 5]), np.zeros((2, 3)), rotations, RansacConfig(), np.random.default_rng(0))
    assert trajectory is None
    with pytest.raises(ValueError, match="rotations"):
        fit_trajectory(np.arange(3), np.zeros((3, 3)), rotations, RansacConfig(), np.random.default_rng(0))


def test_weighted_refit_matches_euclidean_for_identity_metric_and_is_exact():
    tau = np.linspace(0.0, 0.3, 9)
    rng = np.random.default_rng(4)
    points = Trajectory(P0, V0, 0).position(tau * 1e6) + rng.normal(scale=0.05, size=(9, 3))
    gravity = np.asarray(GRAVITY_WORLD_M_S2)
    identity = np.repeat(np.eye(3)[None], 9, axis=0)
    for got, want in zip(least_squares_parabola(tau, points, gravity, identity), least_squares_parabola(tau, points, gravity)):
        np.testing.assert_allclose(got, want, atol=1e-9)
    clean = Trajectory(P0, V0, 0).position(tau * 1e6)
    p0, v0 = least_squares_parabola(tau, clean, gravity, np.repeat(np.diag([1.0, 1.0, 0.2])[None], 9, axis=0))
    np.testing.assert_allclose(p0, P0, atol=1e-9)
    np.testing.assert_allclose(v0, V0, atol=1e-9)


def test_lambda_refit_option_runs_through_ransac():
    t_us, points, rotations, _ = _noisy_throw(5)
    trajectory, _ = fit_trajectory(t_us, points, rotations, RansacConfig(refit_metric="lambda"), np.random.default_rng(5))
    np.testing.assert_allclose(trajectory.p0, P0, atol=0.1)
    np.testing.assert_allclose(trajectory.v0, V0, atol=0.6)
