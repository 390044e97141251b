"""The compiled timestamp-image loops against plain numpy formulations of the same arithmetic."""

import numpy as np
import pytest

from legged_catch.perception.event_kernels import gather_in_box, normalise_window, project_and_add, remove_placed
from legged_catch.perception.events import EventInputError, EventPacket, make_event_packet
from legged_catch.perception.timestamp_image import TimestampImager, constant_rate

from .scenes import TEST_CAMERA

WIDTH, HEIGHT = TEST_CAMERA.width + 40, TEST_CAMERA.height + 40


def numpy_projection(sensor_pixel, t_us, t_mid_us, rate, homography):
    """Flat canvas pixel of each event by the same float32 steps, written with numpy arrays."""
    bearings = TEST_CAMERA.normalised_lookup[sensor_pixel]
    xn, yn = bearings[:, 0], bearings[:, 1]
    dt = (t_us - t_mid_us).astype(np.float32) * np.float32(1e-6)
    wx, wy, wz = rate
    gx = (yn * -wz + wy) * dt + xn
    gy = (xn * wz - wx) * dt + yn
    gz = (yn * wx - xn * wy) * dt + np.float32(1.0)
    h = homography
    z = gx * h[2, 0] + gy * h[2, 1] + gz * h[2, 2]
    u = np.rint((gx * h[0, 0] + gy * h[0, 1] + gz * h[0, 2]) / z)
    v = np.rint((gx * h[1, 0] + gy * h[1, 1] + gz * h[1, 2]) / z)
    inside = (u >= 0) & (u < WIDTH) & (v >= 0) & (v < HEIGHT)
    return np.where(inside, v.astype(np.int64) * WIDTH + u.astype(np.int64), WIDTH * HEIGHT), inside, u, v


def events(n, seed=0):
    rng = np.random.default_rng(seed)
    sensor_pixel = rng.integers(0, TEST_CAMERA.width * TEST_CAMERA.height, n).astype(np.intp)
    t_us = np.sort(rng.integers(0, 5000, n)).astype(np.int64)
    return sensor_pixel, t_us


def canvas_homography(shift_px: float) -> np.ndarray:
    c = TEST_CAMERA
    return np.array([[c.fx, 0.0, c.cx + shift_px], [0.0, c.fy, c.cy + 20.0], [0.0, 0.0, 1.0]], dtype=np.float32)


# shift 200: many events fall off the canvas; an anchor 2^32 us back: offsets beyond int32 (the kernel's other path)
@pytest.mark.parametrize("shift_px, anchor_t_us", [(20.0, -1000), (200.0, -1000), (20.0, -(2**32))])
def test_projection_matches_numpy_and_accumulates(shift_px, anchor_t_us):
    sensor_pixel, t_us = events(5000)
    rate, h = np.array([0.3, -0.8, 0.5], dtype=np.float32), canvas_homography(shift_px)
    sums_counts = np.zeros((WIDTH * HEIGHT + 1, 2), np.float32)
    sums, counts = sums_counts[:, 0], sums_counts[:, 1]
    pixel, seconds = np.empty(t_us.size, np.intp), np.empty(t_us.size, np.float32)
    x, y = (sensor_pixel % TEST_CAMERA.width).astype(np.int16), (sensor_pixel // TEST_CAMERA.width).astype(np.int16)
    x0, y0, x1, y1, occupied = project_and_add(
        x, y, t_us, 2500, TEST_CAMERA.normalised_lookup, TEST_CAMERA.width, rate, h, anchor_t_us, WIDTH, HEIGHT, sums_counts, pixel, seconds,
    )
    expected, inside, u, v = numpy_projection(sensor_pixel, t_us, 2500, rate, h)
    assert np.array_equal(pixel, expected)
    assert (x0, y0, x1, y1) == (u[inside].min(), v[inside].min(), u[inside].max() + 1, v[inside].max() + 1)
    assert occupied == np.unique(expected[inside]).size == np.count_nonzero(counts[:-1])
    assert np.array_equal(counts, np.bincount(expected, minlength=counts.size).astype(np.float32))
    assert np.array_equal(seconds, (t_us - anchor_t_us).astype(np.float32) * np.float32(1e-6))
    np.testing.assert_allclose(sums, np.bincount(expected, weights=seconds, minlength=sums.size), rtol=1e-5, atol=1e-7)
    # Removing every event leaves an exactly empty canvas and reports each emptied pixel once.
    assert remove_placed(pixel, seconds, sums_counts) == occupied
    assert not counts.any() and not sums.any()


def test_normalise_window_is_the_mean_time_since_the_window_start():
    rng = np.random.default_rng(1)
    sums_counts = np.zeros((WIDTH * HEIGHT + 1, 2), np.float32)
    sums, counts = sums_counts[:, 0], sums_counts[:, 1]
    occupied = rng.random(WIDTH * HEIGHT) < 0.3
    counts[:-1][occupied] = rng.integers(1, 5, occupied.sum())
    sums[:] = counts * rng.random(counts.size) * 0.03  # seconds since the anchor
    sums[-1] = counts[-1] = 0
    out = np.full((HEIGHT, WIDTH), np.nan, np.float32)  # uninitialised: every pixel is written
    box = (10, 20, WIDTH - 30, HEIGHT - 5)
    total = normalise_window(sums_counts, 0.004, 1.0 / 0.035, out, *box)
    c, s = counts[:-1].reshape(HEIGHT, WIDTH), sums[:-1].reshape(HEIGHT, WIDTH)
    expected = np.where(c > 0, (s + c * 0.004) / np.maximum(c, 1) / 0.035, 0.0)
    inner = (slice(box[1], box[3]), slice(box[0], box[2]))
    np.testing.assert_allclose(out[inner], expected[inner], rtol=1e-5, atol=1e-6)
    assert total == pytest.approx(expected[inner].sum(), rel=1e-5)  # for the image's mean
    outer = np.ones_like(out, dtype=bool)
    outer[inner] = False
    assert not out[outer].any()  # zeros outside the box


def test_imager_box_holds_every_event_and_occupancy_stays_exact():
    """Across adds, expiry and a re-anchoring, the imager's occupied box and count match a recount."""
    sensor_pixel, t_us = events(20000, seed=2)
    t_us = np.sort(np.random.default_rng(3).integers(0, 60_000, t_us.size)).astype(np.int64)
    x, y = sensor_pixel % TEST_CAMERA.width, sensor_pixel // TEST_CAMERA.width
    imager = TimestampImager(TEST_CAMERA, max_anchor_angle_rad=0.02)
    angle = constant_rate(np.array([0.2, -0.5, 0.1]), 0)
    for t_end in range(5000, 60_001, 5000):
        chosen = (t_us > t_end - 5000) & (t_us <= t_end)
        imager.add(make_event_packet(x[chosen], y[chosen], t_us[chosen], np.ones(chosen.sum()), TEST_CAMERA.width, TEST_CAMERA.height), angle)
        image = imager.image(t_end - 20_000, t_end, angle(np.array([t_end]))[0])
        rows, columns = np.nonzero(image.count)
        x0, y0, x1, y1 = image.box
        assert x0 <= columns.min() and columns.max() < x1 and y0 <= rows.min() and rows.max() < y1
        assert image.mean_of_occupied == pytest.approx(image.normalised_t[image.count > 0].mean(), rel=1e-5)


@pytest.mark.parametrize("box", [(30, 40, 90, 100), (-5, -5, 10, 12), (300, 200, 400, 300), (50, 50, 50, 80), (60, 60, 40, 40)])
def test_gather_in_box_matches_numpy(box):
    rng = np.random.default_rng(4)
    x, y = rng.integers(0, 320, 5000).astype(np.int16), rng.integers(0, 240, 5000).astype(np.int16)
    t = np.sort(rng.integers(0, 10_000, 5000)).astype(np.int64)
    x0, y0, x1, y1 = box
    chosen = (x >= x0) & (x < x1) & (y >= y0) & (y < y1) & (t > 4000)
    every_third = np.zeros(x.size, bool)
    every_third[::3] = True
    for stride, expected in ((1, chosen), (3, chosen & every_third)):
        out_x, out_y, out_t = np.full(2000, -1, np.int16), np.full(2000, -1, np.int16), np.full(2000, -1, np.int64)
        out_t[:7] = 99  # what is there already stays
        n = gather_in_box(x, y, t, *box, 4000, stride, out_x, out_y, out_t, 7)
        assert n == 7 + expected.sum()
        np.testing.assert_array_equal(out_t[:7], 99)
        np.testing.assert_array_equal(out_x[7:n], x[expected])
        np.testing.assert_array_equal(out_y[7:n], y[expected])
        np.testing.assert_array_equal(out_t[7:n], t[expected])


def test_imager_hands_out_the_window_events_of_a_box_after_a_time():
    """What the rim fit reads: the events still in the window, in a sensor box, newer than a time, oldest first."""
    sensor_pixel, _ = events(20000, seed=5)
    t_us = np.sort(np.random.default_rng(6).integers(0, 40_000, sensor_pixel.size)).astype(np.int64)
    x, y = sensor_pixel % TEST_CAMERA.width, sensor_pixel // TEST_CAMERA.width
    imager = TimestampImager(TEST_CAMERA)
    angle = constant_rate(np.zeros(3), 0)
    for t_end in range(5000, 40_001, 5000):
        chosen = (t_us > t_end - 5000) & (t_us <= t_end)
        imager.add(make_event_packet(x[chosen], y[chosen], t_us[chosen], np.ones(chosen.sum()), TEST_CAMERA.width, TEST_CAMERA.height), angle)
        imager.image(t_end - 20_000, t_end, np.zeros(3))
    got_x, got_y, got_t = imager.events_in(100, 50, 180, 120, 28_000)
    expected = (t_us > 28_000) & (x >= 100) & (x < 180) & (y >= 50) & (y < 120)
    np.testing.assert_array_equal(got_t, t_us[expected])
    np.testing.assert_array_equal(got_x, x[expected])
    np.testing.assert_array_equal(got_y, y[expected])
    assert imager.events_in(100, 50, 180, 120, 40_000)[2].size == 0


def test_events_outside_the_sensor_are_refused_and_leave_the_image_unchanged():
    imager = TimestampImager(TEST_CAMERA)
    angle = constant_rate(np.zeros(3), 0)
    imager.add(make_event_packet(np.array([5, 6]), np.array([7, 7]), np.array([10, 20]), np.array([1, 1]), TEST_CAMERA.width, TEST_CAMERA.height), angle)
    bad = EventPacket(np.array([5, TEST_CAMERA.width], np.int16), np.array([7, 7], np.int16), np.array([30, 40]), np.array([1, 1], np.int8))
    with pytest.raises(EventInputError, match="outside the 320x240 sensor"):
        imager.add(bad, angle)
    assert imager.n_events == 2 and imager.image(0, 50, np.zeros(3)).count.sum() == 2
