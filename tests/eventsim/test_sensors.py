"""Lens model and IMU: rays invert the projection; the IMU reads the true motion plus bias."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.camera import CameraConfig, PixelRays
from legged_catch.eventsim.imu import ImuConfig, simulate_imu

GRAVITY = np.array([0.0, 0.0, -9.81])


def test_pixel_rays_invert_the_distorted_projection():
    rays = PixelRays(CameraConfig())
    directions = rays.directions.reshape(3, -1).T
    pixels = rays.project(directions)
    u, v = np.meshgrid(np.arange(640), np.arange(480))
    np.testing.assert_allclose(pixels, np.stack([u.ravel(), v.ravel()], axis=1), atol=1e-3)
    # The calibrated lens sees about 61 x 49 deg (REFERENCE 2: about 57 deg horizontally).
    assert 55 < np.degrees(np.arctan(rays.x_normalized[240].max()) - np.arctan(rays.x_normalized[240].min())) < 65


def test_rect_covering_holds_every_pixel_of_the_box():
    rays = PixelRays(CameraConfig())
    box = ((-0.3, -0.1), (0.05, 0.2))
    u0, v0, u1, v1 = rays.rect_covering(*box)
    inside = (rays.x_normalized >= box[0][0]) & (rays.x_normalized <= box[0][1]) & (rays.y_normalized >= box[1][0]) & (rays.y_normalized <= box[1][1])
    rows, cols = np.nonzero(inside)
    assert rows.min() >= v0 and rows.max() < v1 and cols.min() >= u0 and cols.max() < u1
    assert rays.rect_covering((5.0, 6.0), (0.0, 0.1)) is None


def _turning(rate: float):
    def pose(times):
        poses = np.tile(np.eye(4), (len(times), 1, 1))
        poses[:, :3, :3] = Rotation.from_euler("z", rate * np.asarray(times)[:, None]).as_matrix()
        return poses

    return pose


def test_imu_reads_rate_and_gravity_plus_its_bias():
    imu = simulate_imu(_turning(0.7), 1.0, ImuConfig(), GRAVITY, np.random.default_rng(0))
    assert imu.t.size == 800
    np.testing.assert_allclose(imu.gyro.mean(axis=0) - imu.gyro_bias, [0, 0, 0.7], atol=5e-4)
    np.testing.assert_allclose(imu.acc.mean(axis=0) - imu.acc_bias, [0, 0, 9.81], atol=5e-3)
    noise = ImuConfig().gyro_noise_density * np.sqrt(800.0)
    assert np.std(imu.gyro[:, 0]) == pytest.approx(noise, rel=0.15)


def test_bad_imu_parameters_are_named():
    with pytest.raises(ValueError, match="rate_hz"):
        ImuConfig(rate_hz=0.0)
