"""The paper's worst-case latency model."""

import numpy as np
import pytest

from legged_catch.perception.latency import event_latency_one_shot, event_latency_two_shot, events_beat_frames, frame_latency


def test_frame_latency_cases():
    # 30 fps with 10 ms processing: wait a frame, two frames, then process: 2/30 + 0.01.
    assert frame_latency(1 / 30, 0.01) == pytest.approx(2 / 30 + 0.01)
    # Processing slower than the frame rate: three processing cycles.
    assert frame_latency(1 / 100, 0.02) == pytest.approx(0.06)
    np.testing.assert_allclose(frame_latency(np.array([0.01, 0.05]), 0.02), [0.06, 0.12])


def test_event_latency():
    assert event_latency_two_shot(0.01) == pytest.approx(0.03)
    assert event_latency_one_shot(0.01) == pytest.approx(0.02)


def test_conditions_match_the_latency_curves():
    dt_fps = 1 / 60
    grid = np.linspace(0.001, 0.015, 29)  # processing times below the frame interval
    # Two-shot condition: exact when both methods take the same processing time.
    exact = event_latency_two_shot(grid) < frame_latency(dt_fps, grid)
    np.testing.assert_array_equal(events_beat_frames(grid, dt_fps, grid), exact)
    # One-shot condition: exact whenever frames are processed within a frame interval.
    dt_c_frames = 0.01
    exact = event_latency_one_shot(grid * 2) < frame_latency(dt_fps, dt_c_frames)
    np.testing.assert_array_equal(events_beat_frames(grid * 2, dt_fps, dt_c_frames, one_shot=True), exact)


def test_bad_times_raise():
    with pytest.raises(ValueError, match="dt_c"):
        event_latency_two_shot(-0.01)
    with pytest.raises(ValueError, match="dt_fps"):
        frame_latency(np.nan, 0.01)
