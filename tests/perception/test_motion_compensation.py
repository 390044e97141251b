"""The motion-compensated timestamp image flattens the rotating background's rho."""

import numpy as np

from legged_catch.perception.segmentation import SegmentationConfig, moving_mask
from legged_catch.perception.timestamp_image import mean_timestamp_image
from tests.perception.scenes import TEST_CAMERA, WINDOW_US, window


def _background_rho(events, gyro, t_end_us):
    """The image and the event-weighted spread of rho over its occupied pixels."""
    image = mean_timestamp_image(window(events, t_end_us), TEST_CAMERA, gyro, t_end_us - WINDOW_US, t_end_us)
    occupied = image.occupied
    return image, np.sqrt(np.average(image.rho[occupied] ** 2, weights=image.count[occupied]))


def test_compensation_flattens_rotating_background(rotating_background):
    scene, events = rotating_background
    t_end = 50_000
    raw, spread_raw = _background_rho(events, np.zeros(3), t_end)
    compensated, spread_comp = _background_rho(events, np.asarray(scene.gyro_rad_s), t_end)
    # Without compensation every edge is smeared over the window: rho spreads over +-0.5.
    assert spread_raw > 0.2
    assert spread_comp < 0.4 * spread_raw
    # Warped events pile up: fewer pixels hold the same events.
    assert np.count_nonzero(compensated.occupied) < 0.8 * np.count_nonzero(raw.occupied)


def test_wrong_rotation_sign_does_not_flatten(rotating_background):
    scene, events = rotating_background
    _, spread_comp = _background_rho(events, np.asarray(scene.gyro_rad_s), 50_000)
    _, spread_wrong = _background_rho(events, -np.asarray(scene.gyro_rad_s), 50_000)
    assert spread_wrong > 2.0 * spread_comp


def test_compensated_background_leaves_no_moving_pixels(rotating_background):
    scene, events = rotating_background
    gyro = np.asarray(scene.gyro_rad_s)
    image = mean_timestamp_image(window(events, 50_000), TEST_CAMERA, gyro, 50_000 - WINDOW_US, 50_000)
    mask = moving_mask(image, gyro, SegmentationConfig()).full_mask()
    raw = mean_timestamp_image(window(events, 50_000), TEST_CAMERA, np.zeros(3), 50_000 - WINDOW_US, 50_000)
    raw_mask = moving_mask(raw, np.zeros(3), SegmentationConfig()).full_mask()
    assert mask.mean() < 0.002
    assert raw_mask.mean() > 10 * max(mask.mean(), 1e-5)


def test_rho_is_normalised_by_mean_and_window(static_disc):
    _, events = static_disc
    image = mean_timestamp_image(window(events, 60_000), TEST_CAMERA, np.zeros(3), 60_000 - WINDOW_US, 60_000)
    occupied = image.occupied
    mean_t = image.mean_t_s[occupied].mean()
    np.testing.assert_allclose(image.rho[occupied], (image.mean_t_s[occupied] - mean_t) / 0.035, atol=1e-5)
    np.testing.assert_allclose(image.rho[~occupied], -mean_t / 0.035, atol=1e-5)
    assert image.mean_t_s.max() <= 0.035 + 1e-9
