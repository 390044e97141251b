"""ThrowConfig: the throw's fit and median sizes are checked where they are set."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.perception.throw import ThrowConfig, ThrowTrack


@pytest.mark.parametrize(
    "kwargs, field",
    [({"min_points_for_fit": 1}, "min_points_for_fit"), ({"min_points_for_fit": 60}, "min_points_for_fit"),
     ({"median_window": 0}, "median_window"), ({"reset_after_missed": 0}, "reset_after_missed")],
)
def test_throw_config_refuses_sizes_that_cannot_work(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ThrowConfig(**kwargs)


@pytest.mark.parametrize("min_points", [2, 3, 4])
def test_a_track_is_ready_for_a_fit_after_min_points_detections(min_points):
    track = ThrowTrack(ThrowConfig(min_points_for_fit=min_points))
    for index in range(min_points):
        assert not track.ready
        track.record(index * 10_000, np.full(3, float(index)), np.eye(4))
    assert track.ready
