"""Motion-compensated mean-timestamp image T(x) and its normalisation rho (paper Sec. IV-A).

Each event's undistorted bearing is rotated by the mean gyro rate over the buffer to the end of
the window, ``f' = (I - [w]x (t_end - t_i)) f``, and projected into the rectified image. Events
of the static background then pile up on the same pixels from the whole window (mean timestamp
near the window's middle), while an independently moving object leaves pixels whose mean
timestamp is late, so ``rho = (T - mean(T)) / dT`` singles it out. Both sums are one
``np.bincount`` each, so the cost is linear in the number of events.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.events import EventPacket


@dataclass(frozen=True)
class TimestampImage:
    """Per-pixel mean timestamp (seconds since the window start, 0 where empty), event count and rho.

    rho is ``(T - mean of T over occupied pixels) / dT`` on the whole image, so empty pixels read
    as old (rho = -mean / dT): smoothing then suppresses sparse background events and keeps the
    dense, recent footprint of a moving object.
    """

    mean_t_s: np.ndarray
    count: np.ndarray
    rho: np.ndarray
    duration_s: float

    @property
    def occupied(self) -> np.ndarray:
        """Boolean image of the pixels that received at least one (compensated) event."""
        return self.count > 0


def compensated_pixels(
    events: EventPacket, camera: CameraModel, gyro_rad_s: np.ndarray, t_ref_us: int
) -> tuple[np.ndarray, np.ndarray]:
    """Rectified pixel coordinates (float32) of ``events`` rotated to time ``t_ref_us``.

    ``gyro_rad_s`` is the camera's angular rate in the camera frame (x right, y down, z forward).
    """
    bearing = camera.normalised_lookup[events.y.astype(np.int64) * camera.width + events.x]
    xn, yn = bearing[:, 0], bearing[:, 1]
    dt = ((t_ref_us - events.t_us) * 1e-6).astype(np.float32)
    ax, ay, az = (np.float32(w) * dt for w in np.asarray(gyro_rad_s, dtype=np.float64))
    # f' = f - a x f with f = (xn, yn, 1) and a = w * dt (first-order rotation).
    fx = xn - (ay - az * yn)
    fy = yn - (az * xn - ax)
    fz = 1.0 - (ax * yn - ay * xn)
    return camera.fx * fx / fz + camera.cx, camera.fy * fy / fz + camera.cy


def mean_timestamp_image(
    events: EventPacket,
    camera: CameraModel,
    gyro_rad_s: np.ndarray,
    t_start_us: int,
    t_end_us: int,
) -> TimestampImage:
    """Build T(x) of ``events`` in [t_start_us, t_end_us], compensated with the mean ``gyro_rad_s``.

    Pass a zero rate to get the uncompensated image.
    """
    if t_end_us <= t_start_us:
        raise ValueError(f"window must have positive length, got [{t_start_us}, {t_end_us}] us")
    width, height = camera.width, camera.height
    u, v = compensated_pixels(events, camera, gyro_rad_s, t_end_us)
    ui = np.rint(u).astype(np.int32)
    vi = np.rint(v).astype(np.int32)
    inside = (ui >= 0) & (ui < width) & (vi >= 0) & (vi < height)
    flat = vi[inside] * width + ui[inside]
    t_rel_s = (events.t_us[inside] - t_start_us) * 1e-6
    count = np.bincount(flat, minlength=width * height).reshape(height, width)
    sum_t = np.bincount(flat, weights=t_rel_s, minlength=width * height).reshape(height, width)
    occupied = count > 0
    mean_t = np.divide(sum_t, count, out=np.zeros_like(sum_t), where=occupied).astype(np.float32)
    duration_s = (t_end_us - t_start_us) * 1e-6
    n_occupied = int(np.count_nonzero(occupied))
    mean_of_image = float(mean_t.sum()) / n_occupied if n_occupied else 0.0
    rho = (mean_t - np.float32(mean_of_image)) / np.float32(duration_s)
    return TimestampImage(mean_t_s=mean_t, count=count, rho=rho, duration_s=duration_s)
