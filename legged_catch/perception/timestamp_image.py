"""Motion-compensated mean-timestamp image T(x) and its normalisation rho (paper Sec. IV-A).

Each event's undistorted bearing is rotated by the mean gyro rate over the buffer to the end of
the window, ``f' = (I - [w]x (t_end - t_i)) f``, and projected into the rectified image. Events
of the static background then pile up on the same pixels from the whole window (mean timestamp
near the window's middle), while an independently moving object leaves pixels whose mean
timestamp is late, so ``rho = (T - mean(T)) / dT`` singles it out. The per-pixel sums are one
scattered add per event, so the cost is linear in the number of events.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.events import EventPacket


@dataclass(frozen=True)
class TimestampImage:
    """Per-pixel mean timestamp as a fraction of the window (0 = window start, 1 = end; 0 where empty).

    Kept normalised because everything downstream wants it so: rho is ``T / dT - mean`` (one
    subtraction), thresholds on rho are thresholds on T / dT (:meth:`normalised_t_of_rho`), and
    the flow runs on T / dT. Empty pixels read as old (rho = -mean): smoothing then suppresses
    sparse background events and keeps the dense, recent footprint of a moving object.
    """

    normalised_t: np.ndarray  # (height, width) float32
    event_pixel: np.ndarray  # flat pixel of each event; width * height for events warped outside
    mean_of_occupied: float  # mean of normalised_t over the occupied pixels
    duration_s: float

    @property
    def mean_t_s(self) -> np.ndarray:
        """T(x) in seconds since the window start (float32, 0 where empty)."""
        return self.normalised_t * np.float32(self.duration_s)

    @property
    def count(self) -> np.ndarray:
        """Number of (compensated) events per pixel."""
        height, width = self.normalised_t.shape
        return np.bincount(self.event_pixel, minlength=height * width + 1)[:-1].reshape(height, width)

    @property
    def occupied(self) -> np.ndarray:
        """Boolean image of the pixels that received at least one (compensated) event."""
        return self.count > 0

    @property
    def rho(self) -> np.ndarray:
        """The normalised image (T - mean T) / dT (float32, whole image)."""
        return self.rho_of(self.normalised_t)

    def rho_of(self, normalised_t: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """rho of (smoothed) normalised timestamps; ``out=normalised_t`` converts in place."""
        return np.subtract(normalised_t, np.float32(self.mean_of_occupied), out=out)

    def normalised_t_of_rho(self, rho: float) -> float:
        """The normalised timestamp whose rho is ``rho``."""
        return self.mean_of_occupied + rho


def compensated_pixels(
    events: EventPacket, camera: CameraModel, gyro_rad_s: np.ndarray, t_ref_us: int
) -> tuple[np.ndarray, np.ndarray]:
    """Rectified pixel coordinates (float32) of ``events`` rotated to time ``t_ref_us``.

    ``gyro_rad_s`` is the camera's angular rate in the camera frame (x right, y down, z forward).
    """
    pixel = events.y.astype(np.intp)
    pixel *= camera.width
    pixel += events.x
    bearing = camera.normalised_complex[pixel]
    xn, yn = bearing.real, bearing.imag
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


class TimestampImager:
    """Builds :class:`TimestampImage` s for one camera, reusing one per-pixel accumulator.

    The per-pixel sums live in a preallocated complex64 image (real: sum of timestamps, imag:
    event count), so accumulating, reading back and clearing are one random access per event
    each and nothing of image size is allocated or zeroed per window except the result.
    """

    def __init__(self, camera: CameraModel) -> None:
        self.camera = camera
        self._sums = np.zeros(camera.width * camera.height + 1, dtype=np.complex64)  # + one bin for outside

    def __call__(self, events: EventPacket, gyro_rad_s: np.ndarray, t_start_us: int, t_end_us: int) -> TimestampImage:
        """T(x) of ``events`` in [t_start_us, t_end_us], compensated with the mean ``gyro_rad_s``."""
        if t_end_us <= t_start_us:
            raise ValueError(f"window must have positive length, got [{t_start_us}, {t_end_us}] us")
        width, height = self.camera.width, self.camera.height
        n_pixels = width * height
        u, v = compensated_pixels(events, self.camera, gyro_rad_s, t_end_us)
        flat = np.rint(v, out=v).astype(np.intp)
        column = np.rint(u, out=u).astype(np.intp)
        # One unsigned comparison per axis also catches negative coordinates.
        inside = flat.view(np.uintp) < height
        inside &= column.view(np.uintp) < width
        flat *= width
        flat += column
        # Events warped out of the image go to one extra bin instead of being compacted away.
        np.putmask(flat, ~inside, n_pixels)
        sample = np.empty(flat.size, dtype=np.complex64)
        np.multiply(events.t_us - t_start_us, 1.0 / (t_end_us - t_start_us), out=sample.real, casting="same_kind")
        sample.imag = 1.0
        np.add.at(self._sums, flat, sample)
        # Read everything back at the events' pixels instead of scanning the image, and clear.
        totals = self._sums[flat]
        self._sums[flat] = 0
        mean_at_event = totals.real / totals.imag
        # Each occupied pixel appears count times, so weights 1/count give per-pixel averages.
        pixel_weight = np.divide(inside, totals.imag, dtype=np.float32)
        # Plain ufunc sums, not BLAS: a threaded BLAS dot costs milliseconds on a loaded CPU.
        total_weight = pixel_weight.sum(dtype=np.float64)
        weighted = pixel_weight * mean_at_event
        mean_of_image = float(weighted.sum(dtype=np.float64) / total_weight) if total_weight > 0 else 0.0
        image = np.zeros(n_pixels + 1, dtype=np.float32)
        image[flat] = mean_at_event
        return TimestampImage(
            normalised_t=image[:n_pixels].reshape(height, width), event_pixel=flat,
            mean_of_occupied=mean_of_image, duration_s=(t_end_us - t_start_us) * 1e-6,
        )


def mean_timestamp_image(
    events: EventPacket,
    camera: CameraModel,
    gyro_rad_s: np.ndarray,
    t_start_us: int,
    t_end_us: int,
) -> TimestampImage:
    """Build T(x) of ``events`` in [t_start_us, t_end_us], compensated with the mean ``gyro_rad_s``.

    Pass a zero rate to get the uncompensated image. For a stream of windows keep one
    :class:`TimestampImager` instead, which reuses its accumulator.
    """
    return TimestampImager(camera)(events, gyro_rad_s, t_start_us, t_end_us)
