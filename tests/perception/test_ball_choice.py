"""The ball's box: the one near where the throw puts the ball, else the largest (the reference's choice)."""

import numpy as np
import pytest

from legged_catch.perception.ball_choice import BallChoiceConfig, choose_ball
from legged_catch.perception.camera import CameraModel
from legged_catch.perception.clustering import ClusteringConfig, detect_objects
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.segmentation import Foreground

CAMERA = CameraModel(640, 480, 590.0, 590.0, 320.0, 240.0)
DIAMETER = 0.10
BALL = np.array([0.6, -0.2, 4.0])  # camera frame: about (409, 210) px, 15 px wide
DEPTH = DepthConfig()


def _pixel(point: np.ndarray) -> np.ndarray:
    return np.array([CAMERA.fx * point[0] / point[2] + CAMERA.cx, CAMERA.fy * point[1] / point[2] + CAMERA.cy])


def boxes_of(*, clutter_at: tuple[int, int] = (100, 300), clutter_px: int = 40, ball: bool = True, speck_at: tuple[int, int] | None = None):
    """Boxes of a mask holding the ball's disc, a larger square of clutter and optionally a speck (6 px,
    under the depth's size gate), largest first."""
    mask = np.zeros((CAMERA.height, CAMERA.width), np.uint8)
    v, u = np.mgrid[0 : CAMERA.height, 0 : CAMERA.width]
    if ball:
        centre, radius = _pixel(BALL), 0.5 * CAMERA.focal_length * DIAMETER / np.linalg.norm(BALL)
        mask[(u - centre[0]) ** 2 + (v - centre[1]) ** 2 <= radius**2] = 1
    x, y = clutter_at
    mask[y : y + clutter_px, x : x + clutter_px] = 1
    if speck_at is not None:
        mask[speck_at[1] : speck_at[1] + 6, speck_at[0] : speck_at[0] + 6] = 1
    flow = np.full(mask.shape, 2.0, np.float32)
    return detect_objects(Foreground.from_image(mask, np.zeros(mask.shape, np.float32)), flow, flow, ClusteringConfig())


def bearing_error_px(point: np.ndarray | None, truth: np.ndarray) -> float:
    assert point is not None
    return float(np.linalg.norm(_pixel(point) - _pixel(truth)))


def test_the_box_near_the_prediction_wins_over_a_larger_one():
    boxes = boxes_of()
    assert len(boxes) == 2 and boxes[0].long_side > 2 * boxes[1].long_side  # the clutter is the largest
    predicted = BALL + np.array([0.15, 0.1, 0.3])  # a path some 0.2 m off still points at the ball's box
    assert bearing_error_px(choose_ball(boxes, predicted, CAMERA, DIAMETER, DEPTH, BallChoiceConfig()), BALL) < 2.0


def test_without_a_prediction_or_switched_off_the_largest_box_is_the_ball():
    boxes = boxes_of()
    clutter = choose_ball(boxes, None, CAMERA, DIAMETER, DEPTH, BallChoiceConfig())
    assert bearing_error_px(clutter, BALL) > 100
    off = choose_ball(boxes, BALL, CAMERA, DIAMETER, DEPTH, BallChoiceConfig(enabled=False))
    np.testing.assert_allclose(off, clutter)


def test_with_nothing_near_the_prediction_the_largest_box_is_taken():
    boxes = boxes_of(ball=False)
    chosen = choose_ball(boxes, BALL, CAMERA, DIAMETER, DEPTH, BallChoiceConfig())
    assert chosen is not None and bearing_error_px(chosen, BALL) > 100


def test_a_near_box_that_fails_the_depth_gates_is_passed_over():
    # A speck nearer the prediction than the ball is too small for a depth; the ball, next nearest, is taken.
    # (Blobs closer than about 80 px form one box, so the speck lies farther and the gate is widened.)
    u, v = _pixel(BALL)
    boxes = boxes_of(speck_at=(int(u) + 100, int(v) - 3))
    assert len(boxes) == 3
    predicted = np.array([(u + 103 - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy, 1.0]) * BALL[2]  # on the speck
    wide = BallChoiceConfig(gate_diameters=10.0)
    assert bearing_error_px(choose_ball(boxes, predicted, CAMERA, DIAMETER, DEPTH, wide), BALL) < 2.0
    assert choose_ball([], BALL, CAMERA, DIAMETER, DEPTH, BallChoiceConfig()) is None


def test_a_prediction_behind_the_camera_is_ignored():
    boxes = boxes_of()
    behind = choose_ball(boxes, -BALL, CAMERA, DIAMETER, DEPTH, BallChoiceConfig())
    np.testing.assert_allclose(behind, choose_ball(boxes, None, CAMERA, DIAMETER, DEPTH, BallChoiceConfig()))


@pytest.mark.parametrize("kwargs", [{"gate_diameters": 0.0}, {"min_gate_px": float("nan")}, {"gate_diameters": float("inf")}])
def test_bad_ball_choice_config_is_refused(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        BallChoiceConfig(**kwargs)
