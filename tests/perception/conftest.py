"""Session fixtures: each synthetic scene is simulated once per test session."""

import pytest

from legged_catch.perception.synthetic import SyntheticScene, simulate_events
from tests.perception.scenes import ROTATION_RAD_S, TEST_CAMERA, disc_scene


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
