"""A perfect impact estimator for the closed loop: the true impact point from the ball's first view on.

With it (``evaluate_catch.py --estimator truth``) the same throws, latch rule and policy run with the
frontend replaced by the truth, which separates what perception costs from what the policy's reach
costs. At each update it reports where the ball will cross the catching plane of the base pose of
that instant, in that base frame, and when: what the frontend estimates, without its errors.
Simulation only: no estimator on the robot knows where the ball will cross.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.ground_truth import impact_on_plane
from legged_catch.eventsim.throw import BallisticThrow
from legged_catch.onboard.frames import to_frame
from legged_catch.simrobot.ball_view import ball_in_view


@dataclass(frozen=True)
class TruthEstimate:
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None
    detections: np.ndarray  # one row per update since the ball came into view: each update counts as new


_NONE = TruthEstimate(None, None, np.zeros((0, 3)))


class TruthEstimator:
    """The runner's ImpactEstimator, told each throw by the simulation (``announce``) before it flies."""

    def __init__(self, camera: CameraConfig):
        self.camera = camera
        self._throw: BallisticThrow | None = None
        self._seen = False
        self._transform_world_base: np.ndarray | None = None
        self._transform_world_camera: np.ndarray | None = None
        self._updates = 0

    def announce(self, throw: BallisticThrow) -> None:
        """The next throw, its times on the robot clock."""
        self._throw, self._seen, self._updates = throw, False, 0

    def push_events(self, x: np.ndarray, y: np.ndarray, t_us: np.ndarray, p: np.ndarray) -> None:
        pass

    def push_imu(self, t_us: int, gyro: np.ndarray, acc: np.ndarray) -> None:
        pass

    def push_pose(self, t_us: int, T_world_camera: np.ndarray, T_world_base: np.ndarray) -> None:
        self._transform_world_camera, self._transform_world_base = T_world_camera, T_world_base

    def update(self, t_us: int) -> TruthEstimate:
        throw, base = self._throw, self._transform_world_base
        if throw is None or base is None:
            return _NONE
        t_s = t_us * 1e-6
        self._seen = self._seen or bool(t_s >= throw.release_time and ball_in_view(
            self.camera, self._transform_world_camera, throw.position(t_s))[0])
        impact_s, impact_w = impact_on_plane(throw, base)
        if not self._seen or not t_s < impact_s[0]:
            return _NONE
        self._updates += 1
        return TruthEstimate(to_frame(base, impact_w[0]), float(impact_s[0] - t_s), np.zeros((self._updates, 3)))

    def reset(self) -> None:
        self._throw, self._updates = None, 0
