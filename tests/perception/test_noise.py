"""Sensor noise (background activity up to 300 kev/s at VGA, hot pixels) is filtered out."""

from dataclasses import replace

import numpy as np
import pytest

from legged_catch.perception import Frontend, FrontendConfig
from legged_catch.perception.events import EventPacket
from legged_catch.perception.noise import NoiseFilterConfig, neighbour_support
from legged_catch.perception.synthetic import SyntheticScene, simulate_events
from legged_catch.perception.timestamp_image import TimestampImager, constant_rate
from tests.perception.reference_runs import GRAVITY, T_WORLD_BASE, THROWS, feed, test_frontend_config, throw_scene
from tests.perception.scenes import ROTATION_RAD_S, TEST_CAMERA

NOISE = {"noise_rate_hz": 1.0, "hot_pixel_fraction": 0.001}  # 1 Hz per pixel: 300 kev/s at 640x480


def test_neighbour_support_counts_the_eight_neighbours():
    counts = np.zeros(5 * 4 + 1, dtype=np.float32)  # a 5-wide, 4-high image and the outside bin
    counts[[6, 7, 8, 11, 13, 16, 17, 18, 12]] = 1.0  # the ring around pixel 12 and pixel 12 itself
    assert neighbour_support(counts, np.array([12, 0]), 5).tolist() == [8.0, 1.0]  # pixel 0: only 6 of its neighbours is set
    with pytest.raises(ValueError, match="min_support"):
        NoiseFilterConfig(min_support=-1)


def _noise_only(scene: SyntheticScene):
    return simulate_events(replace(scene, ball_p0=(0.0, 0.0, -5.0), ball_v0=(0.0, 0.0, 0.0), background_contrast=0.0))


def test_filter_drops_noise_and_keeps_edges(rotating_background):
    scene, edges = rotating_background
    noise = _noise_only(replace(scene, **NOISE))
    x, y, t, p = (np.concatenate([getattr(edges, f), getattr(noise, f)]) for f in ("x", "y", "t_us", "p"))
    order = np.argsort(t, kind="stable")
    x, y, t, p = x[order], y[order], t[order], p[order]
    imager = TimestampImager(TEST_CAMERA, noise_filter=NoiseFilterConfig(min_support=2))
    rate = constant_rate(np.asarray(scene.gyro_rad_s), 0)
    for start in range(0, 50_000, 5_000):  # 5 ms steps, as the frontend adds them
        step = (t > start) & (t <= start + 5_000)
        imager.add(EventPacket(x[step], y[step], t[step], p[step]), rate)
    assert imager.n_events + imager.n_rejected == t.size
    assert noise.t_us.size > 3000  # 1 Hz per pixel (and the hot pixels) over 50 ms
    # The filter does not say which events it dropped: the totals bound both kinds.
    assert imager.n_rejected > 0.9 * noise.t_us.size, f"rejected {imager.n_rejected} of {t.size} events, {noise.t_us.size} of them noise"
    assert imager.n_rejected < noise.t_us.size + 0.05 * edges.t_us.size  # few edge events are lost


@pytest.fixture(scope="module")
def noisy_throw():
    scene = replace(throw_scene("sideways"), **NOISE)
    return scene, simulate_events(scene)


def _truth():
    p0, v0 = np.array(THROWS["sideways"][0]), np.array(THROWS["sideways"][1])
    t_imp = -p0[0] / v0[0]
    return p0 + v0 * t_imp + 0.5 * GRAVITY * t_imp**2 - T_WORLD_BASE[:3, 3]


def test_noisy_throw_is_estimated_with_the_filter(noisy_throw):
    scene, events = noisy_throw
    # The filter's effect alone: the acquisition mask ends this synthetic throw 0.162 m off against 0.148 m
    # (docs/experiments/perception.md, session 17).
    estimates = feed(Frontend(test_frontend_config(noise_filter=NoiseFilterConfig(min_support=2), acquisition_segmentation=None)), scene, events)
    final = estimates[max(estimates)]
    assert final.impact_point_base is not None
    assert np.linalg.norm(final.impact_point_base - _truth()) < 0.15


@pytest.fixture(scope="module")
def ball_free_swaying_scene():
    scene = SyntheticScene(TEST_CAMERA, duration_s=0.3, gyro_rad_s=tuple(3.0 * w for w in ROTATION_RAD_S), ball_p0=(0.0, 0.0, -5.0),
                           ball_v0=(0.0, 0.0, 0.0), step_s=5e-4, **NOISE)
    return scene, simulate_events(scene)


@pytest.mark.parametrize("thresholds_at_focal_px", [None, FrontendConfig.thresholds_at_focal_px])
def test_no_impact_estimate_without_a_ball(ball_free_swaying_scene, thresholds_at_focal_px):
    scene, events = ball_free_swaying_scene
    config = test_frontend_config() if thresholds_at_focal_px is None else FrontendConfig(camera=TEST_CAMERA)
    estimates = feed(Frontend(config), scene, events)
    assert all(e.impact_point_base is None and e.trajectory is None for e in estimates.values())
