"""The event model: polarity follows the brightness change, interpolated times, refractory, noise."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.eventsim.camera import PixelRays
from legged_catch.eventsim.event_model import EventModel, EventModelConfig
from legged_catch.eventsim.renderer import BallState, Renderer
from legged_catch.eventsim.scene import Scene, SceneConfig

from tests.eventsim.conftest import small_camera

EXACT = EventModelConfig(threshold_std=0.0, refractory_s=0.0, noise_rate_hz=0.0)


def _one_pixel(config: EventModelConfig, start: float) -> EventModel:
    model = EventModel(config, 1, 1, np.random.default_rng(0))
    model.start(0.0, np.array([[start]]))
    return model


@pytest.mark.parametrize("factor, polarity", [(3.0, 1), (1 / 3.0, -1)])
def test_polarity_and_count_follow_the_log_brightness_change(factor, polarity):
    model = _one_pixel(EXACT, 0.2)
    model.add_sample(0.01, np.array([[0.2 * factor]]), (0, 0, 1, 1))
    events = model.events()
    change = abs(model.log_intensity(0.2 * factor) - model.log_intensity(0.2))
    assert len(events) == int(change // 0.2) > 0
    assert np.all(events.p == polarity)


def test_timestamps_are_interpolated_between_samples():
    model = _one_pixel(EXACT, 0.1)
    start_log = model.log_intensity(0.1)
    end_log = start_log + 1.0  # five crossings of C = 0.2, evenly spaced over 10 ms
    model.add_sample(0.010, np.array([[np.exp(end_log) - EXACT.log_eps]]), (0, 0, 1, 1))
    np.testing.assert_allclose(model.events().t, [2000, 4000, 6000, 8000, 10000], atol=1)


def test_refractory_period_spaces_the_events_of_a_pixel():
    config = EventModelConfig(threshold_std=0.0, refractory_s=2e-3, noise_rate_hz=0.0)
    model = _one_pixel(config, 0.01)
    for step in range(1, 11):  # a fast, steady brightening: 20 crossings in 10 ms
        model.add_sample(step * 1e-3, np.array([[0.01 * np.exp(0.4 * step)]]), (0, 0, 1, 1))
    times = model.events().t
    assert len(times) >= 4
    assert np.all(np.diff(times) >= 2000 - 1)
    assert np.all(model.events().p == 1)


def test_background_noise_rate_and_balance():
    model = EventModel(EventModelConfig(noise_rate_hz=0.5), 200, 100, np.random.default_rng(1))
    model.start(0.0, np.full((100, 200), 0.5))
    model.background_noise(0.0, 2.0)
    events = model.events()
    assert len(events) == pytest.approx(0.5 * 200 * 100 * 2.0, rel=0.05)
    assert np.mean(events.p) == pytest.approx(0.0, abs=0.05)
    assert np.all(np.diff(events.t) >= 0)


def test_hot_pixels_fire_at_their_rate():
    model = EventModel(EventModelConfig(noise_rate_hz=0.0, hot_pixel_fraction=0.01, hot_pixel_rate_hz=40.0), 200, 100, np.random.default_rng(1))
    model.start(0.0, np.full((100, 200), 0.5))
    model.background_noise(0.0, 2.0)
    events = model.events()
    pixels = np.unique(events.y.astype(int) * 200 + events.x)
    assert pixels.size == 200 and set(pixels) == set(model.hot_pixels.tolist())  # 1 % of 20000 pixels
    assert len(events) == pytest.approx(200 * 40.0 * 2.0, rel=0.05)
    with pytest.raises(ValueError, match="hot_pixel_fraction"):
        EventModelConfig(hot_pixel_fraction=1.5)


def test_samples_out_of_order_or_of_the_wrong_shape_are_refused():
    model = _one_pixel(EXACT, 0.2)
    model.add_sample(0.01, np.array([[0.3]]), (0, 0, 1, 1))
    with pytest.raises(ValueError, match="time order"):
        model.add_sample(0.005, np.array([[0.3]]), (0, 0, 1, 1))
    with pytest.raises(ValueError, match="does not match rect"):
        model.add_sample(0.02, np.zeros((2, 2)), (0, 0, 1, 1))
    with pytest.raises(RuntimeError, match="start"):
        EventModel(EXACT, 1, 1, np.random.default_rng(0)).add_sample(0.0, np.zeros((1, 1)), (0, 0, 1, 1))


def test_rendered_ball_appearing_fires_events_whose_polarity_is_the_sign_of_the_change():
    camera = small_camera()
    renderer = Renderer(Scene(SceneConfig(), np.random.default_rng(2)), PixelRays(camera))
    pose = np.eye(4)
    pose[2, 3] = 0.55
    pose = pose @ camera.T_base_camera
    before = renderer.render(pose, None).intensity
    after = renderer.render(pose, BallState(np.array([1.5, 0.0, 0.9]), np.eye(3))).intensity
    model = EventModel(EventModelConfig(noise_rate_hz=0.0), camera.width, camera.height, np.random.default_rng(3))
    model.start(0.0, before)
    model.add_sample(1e-3, after, renderer.full_rect)
    events = model.events()
    assert len(events) > 20
    change = np.log(after + 1e-3) - np.log(before + 1e-3)
    np.testing.assert_array_equal(events.p, np.sign(change[events.y, events.x]).astype(np.int8))
