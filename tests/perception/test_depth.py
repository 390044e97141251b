"""Depth from the ball's size: the across-motion size on the view sphere is unbiased where the
paper's long side reads the ball too close (off the optical axis, and when the mask holds its sweep)."""

import numpy as np
import pytest

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.clustering import ClusteringConfig, detect_objects
from legged_catch.perception.depth import DepthConfig, ball_in_camera
from legged_catch.perception.segmentation import Foreground

CAMERA = CameraModel(640, 480, 590.0, 590.0, 320.0, 240.0)
DIAMETER = 0.10


def _rays() -> np.ndarray:
    v, u = np.mgrid[0 : CAMERA.height, 0 : CAMERA.width]
    rays = np.stack([(u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy, np.ones(u.shape)], axis=-1)
    return rays / np.linalg.norm(rays, axis=-1, keepdims=True)


RAYS = _rays()


def sphere_mask(centres: list[np.ndarray]) -> np.ndarray:
    """Pixels whose ray meets the ball at any of ``centres`` (camera frame): its exact image or sweep."""
    mask = np.zeros((CAMERA.height, CAMERA.width), dtype=bool)
    for centre in centres:
        distance = np.linalg.norm(centre)
        mask |= RAYS @ (centre / distance) > np.cos(np.arcsin(0.5 * DIAMETER / distance))
    return mask.astype(np.uint8)


def box_of(mask: np.ndarray, flow_px: tuple[float, float]):
    flow_u = np.full(mask.shape, flow_px[0], np.float32)
    flow_v = np.full(mask.shape, flow_px[1], np.float32)
    (box,) = detect_objects(Foreground.from_image(mask, np.zeros(mask.shape, np.float32)), flow_u, flow_v, ClusteringConfig())
    return box


def distance_ratio(box, estimator: str, truth: np.ndarray) -> float:
    point = ball_in_camera(box, CAMERA, DIAMETER, DepthConfig(size_estimator=estimator))
    return float(np.linalg.norm(point) / np.linalg.norm(truth))


def test_off_axis_ball_long_side_reads_close_view_sphere_does_not():
    centre = np.array([0.75, 0.0, 1.8])  # 22.6 deg off axis: the image is stretched radially by 1 / cos = 1.08
    box = box_of(sphere_mask([centre]), flow_px=(4.0, -3.0))
    assert distance_ratio(box, "long_side", centre) < 0.95
    assert distance_ratio(box, "across_motion", centre) == pytest.approx(1.0, abs=0.03)


@pytest.mark.parametrize("sweep_m", [0.03, 0.08])
def test_sweep_along_motion_does_not_shrink_the_distance(sweep_m):
    end = np.array([0.05, 0.02, 2.2])
    motion = np.array([0.0, -1.0, -0.3]) / np.linalg.norm([0.0, -1.0, -0.3])  # up in the image, towards us
    centres = [end - s * motion for s in np.linspace(0.0, sweep_m, 12)]
    box = box_of(sphere_mask(centres), flow_px=(0.0, -6.0))
    assert distance_ratio(box, "long_side", end) < 1 / (1 + 0.5 * sweep_m / DIAMETER)
    assert distance_ratio(box, "across_motion", end) == pytest.approx(1.0, abs=0.04)


def test_without_flow_the_view_sphere_long_side_is_used():
    centre = np.array([-0.5, 0.35, 1.6])
    box = box_of(sphere_mask([centre]), flow_px=(0.0, 0.0))
    assert distance_ratio(box, "across_motion", centre) == pytest.approx(1.0, abs=0.03)


def test_position_lies_on_the_box_centre_bearing():
    centre = np.array([0.4, 0.3, 2.0])
    box = box_of(sphere_mask([centre]), flow_px=(3.0, 0.0))
    point = ball_in_camera(box, CAMERA, DIAMETER, DepthConfig(centre="box"))
    u, v = CAMERA.fx * point[0] / point[2] + CAMERA.cx, CAMERA.fy * point[1] / point[2] + CAMERA.cy
    assert (u, v) == pytest.approx(box.center, abs=1e-6)
    np.testing.assert_allclose(point, centre, rtol=0.04, atol=0.02)
    # A whole disc: the leading-edge centre (the default) is the box centre within a pixel.
    np.testing.assert_allclose(ball_in_camera(box, CAMERA, DIAMETER, DepthConfig()), point, atol=0.004)


def test_small_or_cut_boxes_are_rejected():
    far = np.array([0.0, 0.0, 6.0])  # 10 px: below min_size_px
    assert ball_in_camera(box_of(sphere_mask([far]), (2.0, 0.0)), CAMERA, DIAMETER, DepthConfig()) is None
    at_border = np.array([-0.95, 0.0, 1.8])
    assert ball_in_camera(box_of(sphere_mask([at_border]), (2.0, 0.0)), CAMERA, DIAMETER, DepthConfig()) is None


@pytest.mark.parametrize("kwargs, message", [({"size_estimator": "diagonal"}, "size_estimator"), ({"min_flow_px": -1.0}, "min_flow_px"),
                                             ({"min_flow_px": float("nan")}, "min_flow_px"), ({"centre": "middle"}, "centre")])
def test_bad_depth_config_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DepthConfig(**kwargs)


def _pixel_of(point: np.ndarray) -> np.ndarray:
    return np.array([CAMERA.fx * point[0] / point[2] + CAMERA.cx, CAMERA.fy * point[1] / point[2] + CAMERA.cy])


@pytest.mark.parametrize("mask_kind", ["sweep", "crescent"])
def test_leading_edge_centre_is_the_newest_ball_position(mask_kind):
    end = np.array([0.05, 0.02, 2.0])
    motion = np.array([0.0, -1.0, -0.3]) / np.linalg.norm([0.0, -1.0, -0.3])
    if mask_kind == "sweep":  # early: the mask holds the whole sweep, the box centre trails the ball
        mask = sphere_mask([end - s * motion for s in np.linspace(0.0, 0.08, 12)])
    else:  # later: only the newest crescent fires, the box centre leads the ball
        mask = sphere_mask([end]) & (1 - sphere_mask([end - 0.04 * motion]))
    box = box_of(mask, flow_px=(0.0, -6.0))
    truth_px = _pixel_of(end)
    at_box = _pixel_of(ball_in_camera(box, CAMERA, DIAMETER, DepthConfig(centre="box")))
    at_edge = _pixel_of(ball_in_camera(box, CAMERA, DIAMETER, DepthConfig(centre="leading_edge")))
    assert np.linalg.norm(at_box - truth_px) > 3.0
    assert np.linalg.norm(at_edge - truth_px) < 1.5
