"""ThrowConfig: the throw's fit and median sizes are checked where they are set."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.perception.throw import ThrowConfig, ThrowTrack


@pytest.mark.parametrize(
    "kwargs, field",
    [({"min_points_for_fit": 1}, "min_points_for_fit"), ({"min_points_for_fit": 60}, "min_points_for_fit"),
     ({"median_window": 0}, "median_window"), ({"reset_after_missed": 0}, "reset_after_missed"),
     ({"resume_within_m": 0.0}, "resume_within_m"), ({"resume_range_fraction": 0.0}, "resume_range_fraction"),
     ({"resume_range_fraction": 1.0}, "resume_range_fraction")],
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


def test_the_track_keeps_each_detections_range_sigma():
    track = ThrowTrack(ThrowConfig(max_points=4))
    for index, sigma in enumerate([0.01, float("nan"), 0.02, 0.03, 0.04]):
        track.record(index * 10_000, np.full(3, float(index)), np.eye(4), range_sigma=sigma)
    np.testing.assert_array_equal(track.arrays().range_sigma, [np.nan, 0.02, 0.03, 0.04])  # the latest max_points


def _track_with_a_gap(config: ThrowConfig, predicted: np.ndarray | None) -> tuple[ThrowTrack, bool]:
    """Three detections, then as many misses as end a throw, then one detection at (1, 0, 0)."""
    track = ThrowTrack(config)
    for index in range(3):
        track.record(index * 10_000, np.array([0.1 * index, 0.0, 0.0]), np.eye(4))
    for index in range(config.reset_after_missed):
        track.record((3 + index) * 10_000, None, np.eye(4))
    return track, track.record(100_000, np.array([1.0, 0.0, 0.0]), np.eye(4), lambda t_us: predicted)


@pytest.mark.parametrize("predicted", [
    np.array([0.9, 0.1, 0.0]),
    # 0.31 m away, but along the line of sight (the camera sits at the origin): a size-based range 28 % off
    np.array([0.78, 0.05, 0.0]),
])
def test_a_detection_on_the_fitted_path_after_a_gap_continues_the_throw(predicted):
    """The robot's lunge hides the ball for a few updates: the throw goes on if the ball is back on its path."""
    track, new = _track_with_a_gap(ThrowConfig(), predicted=predicted)
    assert not new and len(track) == 4


@pytest.mark.parametrize("config, predicted", [
    (ThrowConfig(), np.array([0.5, 0.0, 0.0])),  # on the line of sight at half the range: another ball
    (ThrowConfig(), np.array([1.0, 0.32, 0.0])),  # 0.32 m across the line of sight
    (ThrowConfig(), None),  # no fit to compare with
    (ThrowConfig(resume_within_m=None), np.array([1.0, 0.0, 0.0])),  # the reference rule: every gap ends a throw
])
def test_after_a_gap_a_detection_off_the_path_starts_a_new_throw(config, predicted):
    track, new = _track_with_a_gap(config, predicted)
    assert new and len(track) == 1


def test_the_fitted_path_is_asked_only_for_a_detection_after_a_gap():
    """The prediction costs a trajectory evaluation: updates without a gap never ask for it."""
    asked = []
    track = ThrowTrack(ThrowConfig())
    for index in range(4):
        track.record(index * 10_000, np.array([0.1 * index, 0.0, 0.0]), np.eye(4), lambda t_us: asked.append(t_us))
    track.record(40_000, None, np.eye(4), lambda t_us: asked.append(t_us))
    assert asked == [] and len(track) == 4
