"""A perfect impact estimator for the closed loop: the true crossing point from the ball's first view on.

With it (``evaluate_catch.py --estimator truth``) the same throws, latch rule and policy run with the
frontend replaced by the truth, which separates what perception costs from what the policy's reach
costs. Simulation only: no estimator on the robot knows where the ball will cross.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.eventsim.recording import Recording
from legged_catch.onboard.frames import to_frame, to_world
from legged_catch.simrobot.catch_trial import first_ball_view_us


@dataclass(frozen=True)
class TruthEstimate:
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None
    detections: np.ndarray  # one row per update since the ball came into view: each update counts as new


_NONE = TruthEstimate(None, None, np.zeros((0, 3)))


class TruthEstimator:
    """The runner's ImpactEstimator, told each throw by the simulation (``announce``) before it flies."""

    def __init__(self):
        self._throw: tuple[int, int, np.ndarray] | None = None  # (first view, crossing time, crossing point world)
        self._transform_world_base: np.ndarray | None = None
        self._updates = 0

    def announce(self, recording: Recording, offset_us: int, transform_world_base: np.ndarray) -> None:
        """The throw that ``recording`` holds starts at robot time ``offset_us``; the robot stands at
        ``transform_world_base``, the base frame of the recording's crossing point."""
        seen_us = first_ball_view_us(recording, offset_us)
        crossing_w = to_world(transform_world_base, recording.crossing_point_base)
        self._throw = None if seen_us is None else (seen_us, int(recording.crossing_t_us) + offset_us, crossing_w)
        self._updates = 0

    def push_events(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, p: np.ndarray) -> None:
        pass

    def push_imu(self, t_us: int, gyro: np.ndarray, acc: np.ndarray) -> None:
        pass

    def push_pose(self, t_us: int, T_world_camera: np.ndarray, T_world_base: np.ndarray) -> None:
        self._transform_world_base = T_world_base

    def update(self, t_us: int) -> TruthEstimate:
        if self._throw is None or self._transform_world_base is None:
            return _NONE
        seen_us, crossing_us, crossing_w = self._throw
        if not seen_us <= t_us < crossing_us:
            return _NONE
        self._updates += 1
        return TruthEstimate(to_frame(self._transform_world_base, crossing_w), (crossing_us - t_us) / 1e6,
                             np.zeros((self._updates, 3)))

    def reset(self) -> None:
        self._throw, self._updates = None, 0
