"""Shared synthetic scenes for the perception tests; each is simulated once per session."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.perception import CameraModel
from legged_catch.perception.events import EventPacket
from legged_catch.perception.synthetic import SyntheticScene, simulate_events

# Half-VGA camera with mild barrel distortion: small enough for quick tests, distorted enough to
# exercise the undistortion lookup.
TEST_CAMERA = CameraModel(320, 240, 300.0, 300.0, 160.0, 120.0, (-0.1, 0.02, 0.0, 0.0, 0.0))
WINDOW_US = 35_000
# Body sway of a robot waiting for the throw; the reference threshold 0.2 + 0.5 |w| must stay
# well below the ceiling of rho (0.5) for a ball to be found at all.
ROTATION_RAD_S = (0.05, 0.12, 0.03)


def window(events, t_end_us: int, length_us: int = WINDOW_US) -> EventPacket:
    """The events with t_end - length < t <= t_end as an EventPacket."""
    keep = (events.t_us > t_end_us - length_us) & (events.t_us <= t_end_us)
    return EventPacket(events.x[keep], events.y[keep], events.t_us[keep], events.p[keep])


def disc_scene(gyro_rad_s) -> SyntheticScene:
    """A 10 cm ball 2.5 m away crossing the view at 5 m/s (about 600 px/s)."""
    return SyntheticScene(TEST_CAMERA, duration_s=0.08, gyro_rad_s=gyro_rad_s,
                          ball_p0=(-0.3, 0.05, 2.5), ball_v0=(5.0, -0.5, 0.0), step_s=5e-4)


@pytest.fixture(scope="session")
def static_disc():
    scene = disc_scene((0.0, 0.0, 0.0))
    return scene, simulate_events(scene)


@pytest.fixture(scope="session")
def rotating_disc():
    scene = disc_scene(ROTATION_RAD_S)
    return scene, simulate_events(scene)


@pytest.fixture(scope="session")
def rotating_background():
    """Only the rotating textured background: the ball is placed behind the camera."""
    scene = SyntheticScene(TEST_CAMERA, duration_s=0.05, gyro_rad_s=(0.3, 0.9, 0.1), ball_p0=(0.0, 0.0, -5.0),
                           ball_v0=(0.0, 0.0, 0.0), step_s=5e-4)
    return scene, simulate_events(scene)


def ground_truth_mask(scene: SyntheticScene, t_s: float, margin_px: float = 0.0) -> np.ndarray:
    """Rectified-image mask of the ball's disc at ``t_s`` grown by ``margin_px``."""
    centre, radius = scene.ball_in_image(t_s)
    v, u = np.mgrid[0 : scene.camera.height, 0 : scene.camera.width]
    return np.hypot(u - centre[0], v - centre[1]) <= radius + margin_px
