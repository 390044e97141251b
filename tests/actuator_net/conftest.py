"""Shared fixtures: one small drive-model data set and one quickly trained net per session."""

from __future__ import annotations

import pytest

from actuator_net.datagen import DataGenConfig, generate_logs
from actuator_net.train import TrainConfig, train


@pytest.fixture(scope="session")
def small_logs():
    """Two 3 s runs of every excitation (about 0.5 s to simulate)."""
    return generate_logs(DataGenConfig(runs_per_excitation=2, duration_s=3.0, seed=7))


@pytest.fixture(scope="session")
def small_training(small_logs):
    """A few epochs of the MLP on the small set: enough to see learning, not a usable net."""
    return train(TrainConfig(epochs=4, batch_size=256, seed=3), small_logs, progress=False)
