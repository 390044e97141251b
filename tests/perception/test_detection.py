"""The ball is found with the right box over a static and over a rotating textured background."""

import cv2
import numpy as np
import pytest

from legged_catch.perception.clustering import (
    ClusteringConfig,
    cluster_components,
    cluster_cost,
    detect_objects,
    find_components,
    rect_gaps,
)
from legged_catch.perception.flow import FlowConfig, foreground_flow
from legged_catch.perception.segmentation import Foreground, SegmentationConfig, moving_mask
from legged_catch.perception.timestamp_image import mean_timestamp_image
from tests.perception.scenes import TEST_CAMERA, WINDOW_US, window

STEP_US = 5_000


def _boxes(scene, events, t_end_us):
    """Run the detection stages on the window ending at ``t_end_us`` (flow from the previous step)."""
    gyro = np.asarray(scene.gyro_rad_s, dtype=float)
    images = []
    for t in (t_end_us - STEP_US, t_end_us):
        image = mean_timestamp_image(window(events, t), TEST_CAMERA, gyro, t - WINDOW_US, t)
        images.append(image.mean_t_s / image.duration_s)
    foreground = moving_mask(image, gyro, SegmentationConfig())
    flow_u, flow_v = foreground_flow(images[0], images[1], foreground, FlowConfig())
    return detect_objects(foreground, flow_u, flow_v, ClusteringConfig())


@pytest.mark.parametrize("scene_name", ["static_disc", "rotating_disc"])
@pytest.mark.parametrize("t_end_us", [65_000, 80_000])
def test_ball_box(scene_name, t_end_us, request):
    scene, events = request.getfixturevalue(scene_name)
    boxes = _boxes(scene, events, t_end_us)
    centre, radius = scene.ball_in_image(t_end_us * 1e-6)
    assert len(boxes) == 1, f"expected only the ball, got {[(b.center, b.size) for b in boxes]}"
    box = boxes[0]
    # The segmented region is the newest part of the ball's sweep, so the box centre leads the
    # true centre a little along the motion, but stays on the ball.
    assert np.hypot(*(np.asarray(box.center) - centre)) < radius
    assert 0.7 * 2 * radius <= box.long_side <= 1.3 * 2 * radius
    # The ball moves right at about 600 px/s, i.e. 3 px per 5 ms step (less against a
    # compensated background, whose own flow is not zero).
    assert 1.5 < box.flow[0] < 4.0 and abs(box.flow[1]) < 1.0


def test_rect_gaps_and_cost():
    rects = np.array([[0, 0, 10, 10], [13, 0, 20, 10], [13, 14, 20, 20]], dtype=float)
    gaps = rect_gaps(rects)
    np.testing.assert_allclose(gaps[0], [0.0, 3.0, 5.0])
    flows = np.array([[1.0, 0.0], [1.0, 0.0], [-2.0, 4.0]])
    rhos = np.array([0.3, 0.3, 0.1])
    cost = cluster_cost(rects, flows, rhos, ClusteringConfig())
    np.testing.assert_allclose(cost[0, 2], 0.2 * 5.0 + 0.2 * 5.0 + 0.8 * 0.2)
    np.testing.assert_allclose(cost, cost.T)


def test_far_blobs_with_different_motion_stay_apart():
    mask = np.zeros((120, 160), np.uint8)
    mask[10:20, 10:20] = 1
    mask[10:20, 24:30] = 1  # 4 px away, same motion: one object
    mask[80:100, 120:150] = 1  # far away: its own object
    flow = np.zeros(mask.shape, np.float32)
    rho = np.full(mask.shape, 0.3, np.float32)
    boxes = detect_objects(Foreground.from_image(mask, rho), flow, flow, ClusteringConfig())
    assert len(boxes) == 2
    assert boxes[0].bounds == (120, 80, 150, 100)
    assert boxes[1].bounds == (10, 10, 30, 20)
    assert boxes[1].pixel_count == 160


def test_empty_mask_gives_no_boxes():
    mask = np.zeros((60, 80), np.uint8)
    zeros = np.zeros(mask.shape, np.float32)
    assert detect_objects(Foreground.from_image(mask, zeros), zeros, zeros, ClusteringConfig()) == []
    assert detect_objects(Foreground.empty(mask.shape), zeros[:0, :0], zeros[:0, :0], ClusteringConfig()) == []


def test_single_component_matches_dbscan():
    mask = np.zeros((40, 40), np.uint8)
    mask[5:15, 5:15] = 1
    zeros = np.zeros(mask.shape, np.float32)
    components = find_components(Foreground.from_image(mask, zeros), zeros, zeros, max_components=64)
    assert cluster_components(components, ClusteringConfig()).tolist() == [0]
    assert cluster_components(components, ClusteringConfig(min_samples=2)).tolist() == [-1]


def test_eps_graph_shortcut_matches_dbscan():
    from sklearn.cluster import DBSCAN

    from legged_catch.perception.clustering import Components

    rng = np.random.default_rng(1)
    for _ in range(50):
        k = int(rng.integers(2, 30))
        corners = rng.uniform(0, 200, (k, 2))
        rects = np.column_stack([corners, corners + rng.uniform(1, 20, (k, 2))])
        components = Components(rects, rng.normal(0, 5, (k, 2)), rng.uniform(-0.5, 0.5, k), np.ones(k), np.zeros((0, 2)), np.zeros(0, int))
        cost = cluster_cost(rects, components.flows, components.rhos, ClusteringConfig())
        expected = DBSCAN(eps=16.0, min_samples=1, metric="precomputed").fit_predict(cost)
        assert cluster_components(components, ClusteringConfig()).tolist() == expected.tolist()


def test_graph_components_number_like_scipy():
    from scipy.sparse.csgraph import connected_components

    from legged_catch.perception.clustering import graph_components

    rng = np.random.default_rng(2)
    for _ in range(200):
        k = int(rng.integers(1, 64))
        adjacent = rng.random((k, k)) < rng.uniform(0.0, 0.2)
        adjacent |= adjacent.T
        np.fill_diagonal(adjacent, True)
        assert graph_components(adjacent).tolist() == connected_components(adjacent, directed=False)[1].tolist()
    chain = np.eye(5, dtype=bool) | np.eye(5, k=1, dtype=bool) | np.eye(5, k=-1, dtype=bool)
    chain[[0, 4], [4, 0]] = False
    assert graph_components(chain[[0, 2, 4, 1, 3]][:, [0, 2, 4, 1, 3]]).tolist() == [0, 0, 0, 0, 0]


def test_components_are_the_bincount_means_of_the_largest_blobs():
    rng = np.random.default_rng(3)
    mask = (rng.random((60, 80)) < 0.08).astype(np.uint8)  # many small blobs
    flow_u, flow_v, rho = (rng.normal(size=mask.shape).astype(np.float32) for _ in range(3))
    foreground = Foreground(mask, rho, (7, 11), (100, 120))
    components = find_components(foreground, flow_u, flow_v, max_components=10)
    n_labels, labels, stats = foreground.blobs
    keep = np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1][:10] + 1
    ys, xs = np.nonzero(mask)
    component = np.full(n_labels, -1)
    component[keep] = np.arange(keep.size)
    component = component[labels[ys, xs]]
    kept = component >= 0
    sizes = np.bincount(component[kept], minlength=keep.size)
    mean = lambda image: np.bincount(component[kept], weights=image[ys, xs][kept], minlength=keep.size) / sizes
    np.testing.assert_array_equal(components.sizes, sizes)
    np.testing.assert_array_equal(components.flows, np.column_stack([mean(flow_u), mean(flow_v)]))
    np.testing.assert_array_equal(components.rhos, mean(rho))
    np.testing.assert_array_equal(components.pixel_xy, np.column_stack([xs[kept] + 7, ys[kept] + 11]))
    np.testing.assert_array_equal(components.pixel_component, component[kept])
    with pytest.raises(ValueError, match="cover the foreground"):
        find_components(foreground, flow_u[:-1], flow_v, max_components=10)


@pytest.mark.parametrize("size", [1, 3, 7])
def test_compiled_smoothing_is_opencvs_gaussian_and_finds_the_box_of_the_passing_pixels(size):
    """The row pass, the column pass and the box of the passing pixels against cv2.sepFilter2D
    with replicated edges on a box of a larger image, at densities from none to half the pixels."""
    from legged_catch.perception.segmentation import gaussian_taps, smooth_and_box, smooth_box

    rng = np.random.default_rng(4)
    taps = gaussian_taps(size, 1.0)
    x0, y0, x1, y1 = 11, 5, 140, 93
    for density in (0.0, 1e-4, 0.01, 0.5):
        image = np.where(rng.random((100, 150)) < density, 0.95, rng.random((100, 150)) * 0.5).astype(np.float32)
        expected = cv2.sepFilter2D(image[y0:y1, x0:x1], cv2.CV_32F, taps, taps, borderType=cv2.BORDER_REPLICATE)
        smoothed = np.empty((y1 - y0, x1 - x0), np.float32)
        smooth_box(image, x0, y0, x1, y1, taps, 0, 0, x1 - x0, y1 - y0, smoothed)
        np.testing.assert_allclose(smoothed, expected, atol=1e-6)
        for threshold in (np.float32(0.8), np.float32(0.3)):  # a few rows with passing pixels, and most rows
            passing = np.zeros((y1 - y0, x1 - x0), np.uint8)
            box = smooth_and_box(image, x0, y0, x1, y1, taps, threshold, 32, passing)
            np.testing.assert_array_equal(passing, smoothed > threshold)
            x, y, w, h = cv2.boundingRect(passing)
            assert box == (x, y, x + w, y + h) if w else box[2] <= box[0]
    for left, top, right, bottom in ((3, y1 - y0 - 7, 12, y1 - y0), (0, 0, 5, 4), (x1 - x0 - 2, 40, x1 - x0, 41)):
        part = np.empty((bottom - top, right - left), np.float32)  # a part of the box: the same values (edges replicated)
        smooth_box(image, x0, y0, x1, y1, taps, left, top, right, bottom, part)
        np.testing.assert_array_equal(part, smoothed[top:bottom, left:right])


def test_compiled_blob_labels_are_opencvs():
    """Labels, count and stats of cv2.connectedComponentsWithStats (8-connected) on masks of
    all densities, crops, odd sizes, and a mask without background."""
    from legged_catch.perception.segmentation import label_blobs

    rng = np.random.default_rng(3)
    masks = [np.ones((5, 7), np.uint8), np.zeros((4, 3), np.uint8), np.ones((1, 9), np.uint8)]
    for k in range(600):
        height, width = rng.integers(1, 70, 2)
        mask = (rng.random((height, width)) < rng.choice([0.01, 0.1, 0.4, 0.6, 0.9])).astype(np.uint8)
        mask = cv2.dilate(mask, np.ones((3, 3), np.uint8)) if k % 3 == 0 else mask
        masks.append(mask[1:, 2:] if k % 5 == 0 and mask.shape[0] > 1 and mask.shape[1] > 2 else mask)
    for mask in masks:
        n_labels, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, cv2.CCL_GRANA)
        compiled = label_blobs(mask)
        assert compiled[0] == n_labels
        np.testing.assert_array_equal(compiled[1], labels)
        np.testing.assert_array_equal(compiled[2], stats)


def test_hull_of_the_row_ends_is_opencvs_hull_of_all_pixels():
    from legged_catch.perception.clustering import row_ends

    rng = np.random.default_rng(0)
    for _ in range(500):
        height, width = rng.integers(1, 60, 2)
        mask = (rng.random((height, width)) < rng.uniform(0.05, 0.9)).astype(np.uint8)
        mask = cv2.dilate(mask, np.ones((int(rng.integers(1, 6)),) * 2, np.uint8))
        ys, xs = np.nonzero(mask)
        if not xs.size:
            continue
        points = np.column_stack([xs, ys]).astype(np.float32) + np.float32(rng.integers(0, 600))
        np.testing.assert_array_equal(cv2.convexHull(row_ends(points)), cv2.convexHull(points))
