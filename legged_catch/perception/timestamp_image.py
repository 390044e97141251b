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
    pixel = events.y.astype(np.intp)
    pixel *= camera.width
    pixel += events.x
    xn, yn = camera.normalised_x[pixel], camera.normalised_y[pixel]
    dt = (t_ref_us - events.t_us).astype(np.float32)
    dt *= np.float32(1e-6)
    wx, wy, wz = (np.float32(w) for w in np.asarray(gyro_rad_s, dtype=np.float64))
    # f' = f - (w dt) x f for f = (xn, yn, 1), first order in the rotation; in place, because
    # at millions of events per second the temporaries cost more than the arithmetic.
    fz = xn * wy
    fz -= yn * wx
    fz *= dt
    fz += 1.0  # 1 - dt (wx yn - wy xn)
    fx = yn * wz
    fx -= wy
    fx *= dt
    fx += xn  # xn - dt (wy - wz yn)
    fy = xn * wz
    fy -= wx
    fy *= -dt
    fy += yn  # yn - dt (wz xn - wx)
    np.divide(fx, fz, out=fx)
    np.divide(fy, fz, out=fy)
    fx *= np.float32(camera.fx)
    fx += np.float32(camera.cx)
    fy *= np.float32(camera.fy)
    fy += np.float32(camera.cy)
    return fx, fy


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
    count = np.bincount(flat, minlength=width * height)
    sum_t = np.bincount(flat, weights=t_rel_s, minlength=width * height)
    # Read everything back at the events' pixels instead of scanning the image: each occupied
    # pixel appears count times, so weights 1/count give per-pixel (not per-event) averages.
    count_at_event = count[flat]
    mean_at_event = sum_t[flat] / count_at_event
    pixel_weight = 1.0 / count_at_event
    # Plain ufunc sums, not BLAS: a threaded BLAS dot costs milliseconds on a loaded CPU.
    mean_of_image = float((pixel_weight * mean_at_event).sum() / pixel_weight.sum()) if flat.size else 0.0
    mean_at_event = mean_at_event.astype(np.float32)
    duration_s = (t_end_us - t_start_us) * 1e-6
    mean_t = np.zeros(width * height, dtype=np.float32)
    mean_t[flat] = mean_at_event
    rho = np.full(width * height, -mean_of_image / duration_s, dtype=np.float32)
    rho[flat] = (mean_at_event - np.float32(mean_of_image)) / np.float32(duration_s)
    shape = (height, width)
    return TimestampImage(mean_t_s=mean_t.reshape(shape), count=count.reshape(shape), rho=rho.reshape(shape), duration_s=duration_s)
