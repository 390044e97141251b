"""When the ball is first in the camera's view: the start of the latency a catch evaluation reports."""

from __future__ import annotations

import numpy as np

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.recording import Recording


def ball_in_view(camera: CameraConfig, T_world_camera: np.ndarray, ball_world: np.ndarray) -> np.ndarray:
    """Whether the ball centre (N, 3) projects into the undistorted image of each camera pose (N, 4, 4)."""
    poses = np.asarray(T_world_camera, dtype=np.float64).reshape(-1, 4, 4)
    ball = np.einsum("nji,nj->ni", poses[:, :3, :3], np.asarray(ball_world, dtype=np.float64).reshape(-1, 3) - poses[:, :3, 3])
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = camera.fx * ball[:, 0] / ball[:, 2] + camera.cx, camera.fy * ball[:, 1] / ball[:, 2] + camera.cy
    return (ball[:, 2] > 0) & (u >= 0) & (u < camera.width) & (v >= 0) & (v < camera.height)


def first_view_us(camera: CameraConfig, times_us: np.ndarray, T_world_camera: np.ndarray, ball_world: np.ndarray,
                  release_t_us: int) -> int | None:
    """The first of ``times_us`` at or after the release with the ball centre in view (None: never)."""
    times_us = np.asarray(times_us)
    after = times_us >= release_t_us
    visible = ball_in_view(camera, np.asarray(T_world_camera)[after], np.asarray(ball_world)[after])
    return int(times_us[after][visible][0]) if visible.any() else None


def first_ball_view_us(recording: Recording, offset_us: int) -> int | None:
    """Robot time the ball centre of a recording (time 0 at ``offset_us``) first projects into its image."""
    fx, fy, cx, cy = recording.camera_intrinsics
    width, height = recording.camera_size
    camera = CameraConfig(width=int(width), height=int(height), fx=float(fx), fy=float(fy), cx=float(cx), cy=float(cy))
    seen = first_view_us(camera, recording.pose_t_us, recording.T_world_camera, recording.ball_position_world,
                         int(recording.release_t_us))
    return None if seen is None else seen + offset_us
