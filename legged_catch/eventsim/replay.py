"""Play a recording into an event frontend at its update rate and score it against the truth.

The frontend is duck-typed (``push_events``, ``push_imu``, ``push_pose``, ``update`` returning
an object with ``impact_point_base``) so the simulator does not depend on one implementation.
Scoring follows the paper's vision table: an impact estimate succeeds when it lies within the
net radius (0.15 m) of the true impact point on the catching plane of the same instant.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.validation import require_positive

NET_RADIUS = 0.15  # m (net diameter 0.3 m)


class EventFrontend(Protocol):
    def push_events(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, p: np.ndarray) -> None: ...
    def push_imu(self, t_us: np.ndarray, gyro_rad_s: np.ndarray, acc_m_s2: np.ndarray) -> None: ...
    def push_pose(self, t_us: int, T_world_camera: np.ndarray, T_world_base: np.ndarray) -> None: ...
    def update(self, t_us: int) -> Any: ...


@dataclass
class ReplayResult:
    """Per-update estimates and errors of one throw, and the summary the table needs."""

    update_t_us: np.ndarray  # (U,)
    estimates: np.ndarray  # (U, 3), NaN where the frontend had none
    errors: np.ndarray  # (U,), NaN where the frontend had none
    processing_s: np.ndarray  # (U,) wall time of pushing the new data and the update
    release_t_us: int
    crossing_t_us: int

    @property
    def before_crossing(self) -> np.ndarray:
        return self.update_t_us < self.crossing_t_us

    @property
    def final_error(self) -> float:
        """Error of the last estimate before the ball reaches the catching plane (inf: none)."""
        valid = np.flatnonzero(self.before_crossing & np.isfinite(self.errors))
        return float(self.errors[valid[-1]]) if valid.size else float("inf")

    @property
    def success(self) -> bool:
        return self.final_error < NET_RADIUS

    @property
    def first_estimate_delay_s(self) -> float:
        """Time from the release to the first impact estimate (NaN: none before the crossing)."""
        valid = np.flatnonzero(self.before_crossing & np.isfinite(self.errors) & (self.update_t_us >= self.release_t_us))
        return float(self.update_t_us[valid[0]] - self.release_t_us) * 1e-6 if valid.size else float("nan")

    @property
    def estimate_success_fraction(self) -> float:
        """Fraction of all estimates before the crossing within the net radius (NaN: none)."""
        errors = self.errors[self.before_crossing & np.isfinite(self.errors)]
        return float(np.mean(errors < NET_RADIUS)) if errors.size else float("nan")


def replay(recording: Recording, frontend: EventFrontend, rate_hz: float = 100.0) -> ReplayResult:
    """Feed ``recording`` into ``frontend`` in steps of 1/rate_hz and score every update."""
    require_positive("replay rate_hz", rate_hz)
    r = recording
    step_us = int(round(1e6 / rate_hz))
    update_times = np.arange(r.pose_t_us[0] + step_us, r.pose_t_us[-1] + 1, step_us)
    event_cut = np.searchsorted(r.events_t_us, update_times, side="right")
    imu_cut = np.searchsorted(r.imu_t_us, update_times, side="right")
    pose_cut = np.searchsorted(r.pose_t_us, update_times, side="right")
    estimates = np.full((update_times.size, 3), np.nan)
    processing = np.zeros(update_times.size)
    event_start = imu_start = pose_start = 0
    for index, t_us in enumerate(update_times):
        tic = time.perf_counter()
        if event_cut[index] > event_start:
            window = slice(event_start, event_cut[index])
            frontend.push_events(r.events_x[window], r.events_y[window], r.events_t_us[window], r.events_p[window])
        if imu_cut[index] > imu_start:
            window = slice(imu_start, imu_cut[index])
            frontend.push_imu(r.imu_t_us[window], r.imu_gyro_rad_s[window], r.imu_acc_m_s2[window])
        for pose in range(pose_start, pose_cut[index]):
            frontend.push_pose(int(r.pose_t_us[pose]), r.T_world_camera[pose], r.T_world_base[pose])
        estimate = frontend.update(int(t_us))
        processing[index] = time.perf_counter() - tic
        event_start, imu_start, pose_start = event_cut[index], imu_cut[index], pose_cut[index]
        if estimate.impact_point_base is not None:
            estimates[index] = estimate.impact_point_base
    truth = r.impact_point_base[np.maximum(pose_cut - 1, 0)]  # the base pose the frontend last saw
    errors = np.linalg.norm(estimates - truth, axis=1)
    return ReplayResult(update_times, estimates, errors, processing, int(r.release_t_us), int(r.crossing_t_us))
