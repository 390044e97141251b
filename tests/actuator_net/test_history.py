"""History offsets become interpolation weights; 7.5 ms at 200 Hz is the mean of two samples."""

from __future__ import annotations

import numpy as np
import pytest

from actuator_net.history import history_weights, lagged_inputs


def test_hwangbo_offsets_at_200_hz():
    np.testing.assert_allclose(history_weights([0.0, 0.0075, 0.015], 0.005),
                               [[1, 0, 0, 0], [0, 0.5, 0.5, 0], [0, 0, 0, 1]])


def test_lagged_inputs_read_the_past():
    ramp = np.arange(6.0)[:, None]
    inputs = lagged_inputs(ramp, history_weights([0.0, 0.0075, 0.015], 0.005))
    np.testing.assert_allclose(inputs[:, 0], [[3, 1.5, 0], [4, 2.5, 1], [5, 3.5, 2]])


@pytest.mark.parametrize("offsets", [[], [-0.005], [float("nan")]])
def test_bad_offsets(offsets):
    with pytest.raises(ValueError, match="history offsets"):
        history_weights(offsets, 0.005)
