"""Synthetic scenes and helpers shared by the perception tests."""

from __future__ import annotations

from legged_catch.perception import CameraModel
from legged_catch.perception.events import EventPacket
from legged_catch.perception.synthetic import SyntheticScene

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
