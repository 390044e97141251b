"""Shared fixtures: a quarter-resolution camera keeps full simulations to about a second."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.simulator import SimulationConfig, simulate_throw
from legged_catch.eventsim.throw import ThrowConfig

QUARTER = 4


def small_camera() -> CameraConfig:
    full = CameraConfig()
    return CameraConfig(
        width=full.width // QUARTER,
        height=full.height // QUARTER,
        fx=full.fx / QUARTER,
        fy=full.fy / QUARTER,
        cx=full.cx / QUARTER,
        cy=full.cy / QUARTER,
    )


@pytest.fixture(scope="session")
def small_config() -> SimulationConfig:
    return SimulationConfig(camera=small_camera(), throw=ThrowConfig(speed_range=(12.0, 12.0)))


@pytest.fixture(scope="session")
def small_recording(small_config):
    recording, _ = simulate_throw(small_config, seed=3)
    return recording


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)
