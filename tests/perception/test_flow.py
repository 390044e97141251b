"""Dense Lucas-Kanade recovers a known shift, and only works inside the foreground box."""

import cv2
import numpy as np

from legged_catch.perception.flow import FlowConfig, foreground_box, foreground_flow, lucas_kanade
from legged_catch.perception.segmentation import Foreground


def _blob(shape, centre, sigma=6.0):
    v, u = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
    return np.exp(-((u - centre[0]) ** 2 + (v - centre[1]) ** 2) / (2 * sigma**2)).astype(np.float32)


def test_lucas_kanade_recovers_subpixel_shift():
    shape = (120, 160)
    previous = _blob(shape, (80.0, 60.0))
    current = _blob(shape, (81.5, 59.2))
    u, v = lucas_kanade(previous, current, FlowConfig())
    assert abs(u[60, 80] - 1.5) < 0.2
    assert abs(v[60, 80] + 0.8) < 0.2


def _numpy_lucas_kanade(previous, current, config):
    """The same LK written as numpy array operations (the compiled steps must match it)."""
    def box(image, size):
        return cv2.boxFilter(image, cv2.CV_32F, (size, size), borderType=cv2.BORDER_REPLICATE)
    i0, i1 = box(previous, config.prefilter_px), box(current, config.prefilter_px)
    mean_image = 0.5 * (i0 + i1)
    ix = cv2.Sobel(mean_image, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    iy = cv2.Sobel(mean_image, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    it = i1 - i0
    w = config.window_px
    sxx, syy, sxy, sxt, syt = box(ix * ix, w), box(iy * iy, w), box(ix * iy, w), box(ix * it, w), box(iy * it, w)
    det = sxx * syy - sxy * sxy
    valid = det > config.min_determinant
    safe = np.where(valid, det, 1.0)
    u = np.where(valid, (sxy * syt - syy * sxt) / safe, 0.0).astype(np.float32)
    v = np.where(valid, (sxy * sxt - sxx * syt) / safe, 0.0).astype(np.float32)
    return box(u, config.postfilter_px), box(v, config.postfilter_px)


def test_lucas_kanade_is_the_numpy_formulation_to_float32_rounding():
    """The compiled flow against OpenCV's box filters and Sobel with numpy between them (its sums
    slide in another order: a few ulps apart)."""
    rng = np.random.default_rng(5)
    previous = (_blob((70, 90), (40.0, 30.0)) + 0.1 * rng.random((70, 90))).astype(np.float32)
    current = (_blob((70, 90), (41.2, 30.5)) + 0.1 * rng.random((70, 90))).astype(np.float32)
    previous[:, :40] = current[:, :40] = 0.3  # no texture there: the determinant gate is exercised too
    for got, want in zip(lucas_kanade(previous, current, FlowConfig()), _numpy_lucas_kanade(previous, current, FlowConfig())):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
        assert np.count_nonzero(want) > 1000 and np.array_equal(got == 0, want == 0)


def test_flow_on_a_box_is_the_whole_images_flow_bit_for_bit():
    from legged_catch.perception.flow import _lucas_kanade_on

    rng = np.random.default_rng(6)
    shape = (150, 200)
    previous = (_blob(shape, (90.0, 70.0), 9.0) + 0.05 * rng.random(shape)).astype(np.float32)
    current = (_blob(shape, (91.3, 69.4), 9.0) + 0.05 * rng.random(shape)).astype(np.float32)
    u, v = lucas_kanade(previous, current, FlowConfig())
    for x0, y0, x1, y1 in [(80, 60, 110, 85), (0, 0, 25, 30), (170, 120, 200, 150), (5, 100, 60, 150)]:  # inside, at the edges
        got_u, got_v = _lucas_kanade_on(previous, current, (x0, y0, x1, y1), FlowConfig())
        np.testing.assert_array_equal(got_u, u[y0:y1, x0:x1])
        np.testing.assert_array_equal(got_v, v[y0:y1, x0:x1])


def test_foreground_flow_is_zero_outside_the_box():
    shape = (240, 320)
    previous, current = _blob(shape, (100.0, 100.0)), _blob(shape, (101.0, 100.0))
    mask = np.zeros(shape, np.uint8)
    cv2.circle(mask, (100, 100), 8, 1, -1)
    u, v = foreground_flow(previous, current, Foreground.from_image(mask, np.zeros(shape, np.float32)), FlowConfig())
    x0, y0, x1, y1 = foreground_box(mask, FlowConfig().roi_std)
    assert x0 <= 92 and x1 >= 109 and y0 <= 92 and y1 >= 109
    assert np.all(u[:, x1:] == 0) and np.all(u[:y0] == 0)
    assert abs(u[100, 100] - 1.0) < 0.15 and abs(v[100, 100]) < 0.15


def test_foreground_box_of_empty_mask_is_none():
    assert foreground_box(np.zeros((10, 10), np.uint8), 2.5) is None


def _box_from_opencv_moments(mask: np.ndarray, roi_std: float) -> tuple[int, int, int, int] | None:
    """The reference the compiled box replaced: mean +- roi_std std from cv2.moments."""
    moments = cv2.moments(mask, binaryImage=True)
    count = moments["m00"]
    if count == 0:
        return None
    centre = np.array([moments["m10"], moments["m01"]]) / count
    spread = np.sqrt(np.array([moments["mu20"], moments["mu02"]]) / count)
    low = np.maximum(0, np.floor(centre - roi_std * spread)).astype(int)
    high = np.minimum([mask.shape[1], mask.shape[0]], np.ceil(centre + roi_std * spread).astype(int) + 1)
    return int(low[0]), int(low[1]), int(high[0]), int(high[1])


def test_foreground_box_is_the_box_of_opencvs_moments():
    """On random masks (sparse to dense, cropped views, 0 / 1 and 0 / 255) the compiled moments
    give OpenCV's box exactly."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        height, width = rng.integers(1, 120, 2)
        mask = ((rng.random((height, width)) < rng.choice([0.0, 0.002, 0.05, 0.4, 0.95])) * rng.choice([1, 255])).astype(np.uint8)
        view = mask[:, rng.integers(0, width) :] if rng.random() < 0.3 else mask
        roi_std = float(rng.choice([1.0, 2.5, 3.7]))
        assert foreground_box(view, roi_std) == _box_from_opencv_moments(view, roi_std)


def test_flow_on_blob_rectangles_equals_flow_on_the_whole_box():
    """Two blobs far apart: the flow at their pixels is the flow of the whole foreground box."""
    shape = (240, 320)
    previous = _blob(shape, (60.0, 60.0)) + _blob(shape, (250.0, 180.0))
    current = _blob(shape, (61.0, 60.5)) + _blob(shape, (249.0, 180.0))
    mask = np.zeros(shape, np.uint8)
    cv2.circle(mask, (60, 60), 5, 1, -1)
    cv2.circle(mask, (250, 180), 5, 1, -1)
    u, v = foreground_flow(previous, current, Foreground.from_image(mask, np.zeros(shape, np.float32)), FlowConfig())
    x0, y0, x1, y1 = foreground_box(mask, FlowConfig().roi_std)
    whole_u, whole_v = lucas_kanade(previous, current, FlowConfig())
    inside = np.zeros(shape, bool)
    inside[y0:y1, x0:x1] = True
    moving = (mask > 0) & inside
    np.testing.assert_allclose(u[moving], whole_u[moving], atol=1e-5)
    np.testing.assert_allclose(v[moving], whole_v[moving], atol=1e-5)
    assert abs(u[60, 60] - 1.0) < 0.2 and abs(u[180, 250] + 1.0) < 0.2
