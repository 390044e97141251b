"""Replaying a recording into a frontend: data arrives in order and scoring uses the truth."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from legged_catch.eventsim.replay import NET_RADIUS, replay


class OracleFrontend:
    """Answers with the recorded truth shifted by ``offset`` once the ball has flown ``delay_us``."""

    def __init__(self, recording, offset=np.zeros(3), delay_us=50_000):
        self.recording, self.offset, self.delay_us = recording, offset, delay_us
        self.last_event_t = -1
        self.event_count = 0
        self.pose_t: list[int] = []

    def push_events(self, x, y, t_us, p):
        assert t_us[0] >= self.last_event_t
        self.last_event_t = int(t_us[-1])
        self.event_count += len(t_us)

    def push_imu(self, t_us, gyro_rad_s, acc_m_s2):
        assert gyro_rad_s.shape == (len(t_us), 3)

    def push_pose(self, t_us, T_world_camera, T_world_base):
        self.pose_t.append(t_us)

    def update(self, t_us):
        assert self.last_event_t <= t_us
        r = self.recording
        if t_us < r.release_t_us + self.delay_us:
            return SimpleNamespace(impact_point_base=None)
        index = np.searchsorted(r.pose_t_us, t_us, side="right") - 1
        assert self.pose_t[-1] == r.pose_t_us[index]
        return SimpleNamespace(impact_point_base=r.impact_point_base[index] + self.offset)


def test_an_exact_frontend_scores_full_success(small_recording):
    frontend = OracleFrontend(small_recording)
    result = replay(small_recording, frontend, rate_hz=100.0)
    assert frontend.event_count == np.sum(small_recording.events_t_us <= result.update_t_us[-1])
    assert result.success and result.final_error == pytest.approx(0.0, abs=1e-12)
    assert result.estimate_success_fraction == 1.0
    assert result.first_estimate_delay_s == pytest.approx(0.05, abs=0.0101)


def test_an_offset_beyond_the_net_radius_fails_and_no_estimate_is_inf(small_recording):
    off = replay(small_recording, OracleFrontend(small_recording, offset=np.array([0.0, NET_RADIUS + 0.01, 0.0])))
    assert not off.success and off.final_error == pytest.approx(NET_RADIUS + 0.01)
    silent = replay(small_recording, OracleFrontend(small_recording, delay_us=10**9))
    assert silent.final_error == float("inf") and np.isnan(silent.first_estimate_delay_s)
    with pytest.raises(ValueError, match="rate_hz"):
        replay(small_recording, OracleFrontend(small_recording), rate_hz=0.0)
