"""frontend_for: the frontend that replay scripts build from a recording's camera and ball."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from legged_catch.perception.recorded import frontend_for
from legged_catch.perception.throw import ThrowConfig


def test_frontend_takes_the_recordings_camera_ball_and_settings():
    recording = SimpleNamespace(camera_size=np.array([640, 480]), camera_intrinsics=np.array([320.0, 321.0, 319.5, 239.5]),
                                camera_distortion=np.zeros(5), ball_diameter=np.float64(0.1))
    frontend = frontend_for(recording, size_estimator="long_side", sigma_z2=5.0, centre="box", throw=ThrowConfig(min_points_for_fit=3, median_window=1))
    config = frontend.config
    assert (config.camera.width, config.camera.height) == (640, 480)
    assert (config.camera.fx, config.camera.fy) == (320.0, 321.0)
    assert config.ball_diameter == 0.1
    assert (config.depth.size_estimator, config.depth.centre, config.ransac.sigma_z2) == ("long_side", "box", 5.0)
    assert (config.throw.min_points_for_fit, config.throw.median_window) == (3, 1)
