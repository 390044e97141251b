"""Pixel thresholds mean the same angles with any lens: a 90 deg camera finds the ball too."""

import numpy as np
import pytest

from legged_catch.perception import CameraModel, Frontend, FrontendConfig
from legged_catch.perception.camera import REFERENCE_FOCAL_PX
from legged_catch.perception.clustering import ClusteringConfig, cluster_cost
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.synthetic import simulate_events
from tests.perception.reference_runs import GRAVITY, T_WORLD_BASE, WIDE_LENS_THROW, feed, run_summary, throw_scene

WIDE_VGA = CameraModel.pinhole(640, 480, 90.0)  # fx = 320: the ball is half as wide as with the reference lens
WIDE_SMALL = CameraModel.pinhole(320, 240, 90.0)  # fx = 160: the end-to-end test's sensor


def test_pinhole_field_of_view():
    assert WIDE_VGA.fx == pytest.approx(320.0) and (WIDE_VGA.cx, WIDE_VGA.cy) == (320.0, 240.0)
    with pytest.raises(ValueError, match="horizontal_fov_deg"):
        CameraModel.pinhole(640, 480, 180.0)


def test_thresholds_scale_with_the_focal_length():
    reference = Frontend(FrontendConfig(camera=CameraModel.dvxplorer_reference()))
    wide = Frontend(FrontendConfig(camera=WIDE_VGA))
    scale = 320.0 / REFERENCE_FOCAL_PX
    assert reference.config.pixels_per_threshold_pixel == pytest.approx(1.0, abs=1e-3)
    assert wide._depth.min_size_px == pytest.approx(DepthConfig.min_size_px * scale) and wide._depth.border_px == pytest.approx(2.0 * scale)
    assert (wide._flow.prefilter_px, wide._flow.window_px, wide._flow.postfilter_px) == (9, 13, 9)  # odd, nearest to 8.1 / 13.5 / 8.1
    # The same gap and flow difference in angle cost the same with both lenses.
    rects = np.array([[0.0, 0.0, 10.0, 10.0], [30.0, 0.0, 40.0, 10.0]])
    flows = np.array([[0.0, 0.0], [4.0, 0.0]])
    rhos = np.array([0.1, 0.2])
    at_reference = cluster_cost(rects, flows, rhos, reference._clustering)[0, 1]
    at_wide = cluster_cost(rects * scale, flows * scale, rhos, wide._clustering)[0, 1]
    assert at_wide == pytest.approx(at_reference, rel=1e-3)
    # None keeps them as pixels of the camera.
    assert Frontend(FrontendConfig(camera=WIDE_VGA, thresholds_at_focal_px=None))._depth.min_size_px == DepthConfig.min_size_px
    with pytest.raises(ValueError, match="thresholds_at_focal_px"):
        FrontendConfig(camera=WIDE_VGA, thresholds_at_focal_px=0.0)
    assert ClusteringConfig().scaled(1.0) == ClusteringConfig()


@pytest.fixture(scope="module")
def wide_lens_throw():
    scene = throw_scene("wide_lens", camera=WIDE_SMALL)
    return scene, simulate_events(scene)


def test_wide_lens_throw_is_caught_only_with_thresholds_in_camera_terms(wide_lens_throw):
    scene, events = wide_lens_throw
    p0, v0 = np.array(WIDE_LENS_THROW[0]), np.array(WIDE_LENS_THROW[1])
    t_imp = -p0[0] / v0[0]
    truth = p0 + v0 * t_imp + 0.5 * GRAVITY * t_imp**2 - T_WORLD_BASE[:3, 3]
    assert 2 * scene.ball_in_image(0.1)[1] < DepthConfig.min_size_px  # the ball is narrower than the gate in pixels
    in_pixels = feed(Frontend(FrontendConfig(camera=WIDE_SMALL, thresholds_at_focal_px=None)), scene, events)
    assert not np.isfinite(run_summary(in_pixels)["detection"]).any()
    in_angles = feed(Frontend(FrontendConfig(camera=WIDE_SMALL)), scene, events)
    final = in_angles[max(in_angles)]
    assert np.isfinite(run_summary(in_angles)["detection"][:, 0]).sum() > 30
    assert final.impact_point_base is not None and np.linalg.norm(final.impact_point_base - truth) < 0.15
