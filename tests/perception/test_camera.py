"""Camera model: OpenCV undistortion per pixel, back-projection."""

import numpy as np
import pytest

from legged_catch.perception import CameraModel
from legged_catch.perception.depth import depth_from_size


def test_lookup_inverts_the_distortion():
    camera = CameraModel.dvxplorer_reference()
    lookup = camera.normalised_lookup
    assert lookup.shape == (640 * 480, 2)
    pixels = np.array([[0, 0], [639, 479], [320, 240], [100, 400]])
    normalised = lookup[pixels[:, 1] * 640 + pixels[:, 0]]
    np.testing.assert_allclose(camera.distort_normalised(normalised), pixels, atol=0.05)
    # Strong barrel distortion: the corner's bearing lies further out than the pinhole's.
    pinhole_corner = (np.array([0.0, 0.0]) - [camera.cx, camera.cy]) / [camera.fx, camera.fy]
    assert np.all(np.abs(lookup[0]) > np.abs(pinhole_corner))


def test_backprojection_and_depth_from_size():
    camera = CameraModel(640, 480, 600.0, 600.0, 320.0, 240.0)
    depth = depth_from_size(30.0, 0.10, camera.focal_length)
    assert depth == 2.0
    point = camera.backproject(380.0, 240.0, depth)
    np.testing.assert_allclose(point, [0.2, 0.0, 2.0])


@pytest.mark.parametrize("dist", [(-0.4566, 0.5762, -0.0022, -0.0015, 0.0), (0.1, -0.05, 0.001, 0.002),
                                  (0.1, -0.05, 0.001, 0.002, 0.01, 0.02, -0.01, 0.005)])
def test_one_point_is_distorted_as_opencv_distorts_it(dist):
    camera = CameraModel(640, 480, 593.0, 590.0, 320.0, 240.0, dist)
    xy = np.random.default_rng(0).uniform(-0.5, 0.5, (50, 2))
    np.testing.assert_allclose([camera.distort_point(*p) for p in xy], camera.distort_normalised(xy), atol=1e-9)
