"""Validated event and IMU arrays: the one place where malformed sensor input is rejected.

Everything downstream assumes integer pixel coordinates inside the sensor, microsecond
timestamps that never go backwards and polarity in {-1, +1}; checking that once here keeps the
pipeline free of defensive code and turns bad input into an error that names the problem.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np


class EventInputError(ValueError):
    """Raised for event, IMU or pose input that is malformed (shape, dtype, range, order)."""


@dataclass(frozen=True)
class EventPacket:
    """A time-ordered batch of events: pixel x, y (int16), t in microseconds (int64), p in {-1, +1} (int8)."""

    x: np.ndarray
    y: np.ndarray
    t_us: np.ndarray
    p: np.ndarray

    def __len__(self) -> int:
        return int(self.t_us.shape[0])

    def slice(self, start: int, stop: int) -> "EventPacket":
        """The events with index in [start, stop) (views, no copy)."""
        return EventPacket(self.x[start:stop], self.y[start:stop], self.t_us[start:stop], self.p[start:stop])

    @staticmethod
    def concatenate(packets: list["EventPacket"]) -> "EventPacket":
        """One packet holding all events of ``packets`` in order."""
        if len(packets) == 1:
            return packets[0]
        return EventPacket(*(np.concatenate([getattr(pk, f) for pk in packets]) for f in ("x", "y", "t_us", "p")))


def _as_1d(name: str, values, kinds: str) -> np.ndarray:
    array = np.asarray(values)
    if array.ndim != 1:
        raise EventInputError(f"{name} must be a 1-D array, got shape {array.shape}")
    if array.dtype.kind not in kinds:
        raise EventInputError(f"{name} has dtype {array.dtype}; expected {'integer' if kinds == 'iu' else 'numeric'} values")
    if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
        raise EventInputError(f"{name} contains NaN or infinite values")
    return array


def _integral(name: str, array: np.ndarray) -> np.ndarray:
    """``array`` itself if integer; floats are accepted only when they hold whole numbers."""
    if array.dtype.kind in "iu":
        return array
    if not np.all(array == np.round(array)):
        raise EventInputError(f"{name} must hold whole numbers (pixels / microseconds), got fractional values")
    return array.astype(np.int64)


def _check_range(name: str, values: np.ndarray, size: int) -> None:
    low, high = values.min(), values.max()
    if low < 0 or high >= size:
        raise EventInputError(f"{name} outside the sensor [0, {size}): min {low}, max {high}")


def make_event_packet(x, y, t_us, p, width: int, height: int, not_before_us: int | None = None) -> EventPacket:
    """Validate raw event arrays and return them as an :class:`EventPacket`.

    ``p`` may be {0, 1} or {-1, +1} (bool too); ``not_before_us`` is the last timestamp already
    accepted, so that a stream pushed in pieces cannot go backwards between pieces either.
    """
    packet = _packet_of_sensor_arrays(x, y, t_us, p, width, height)
    if packet is None:  # other dtypes, or input to reject: the checks below name the problem
        packet = _checked_packet(x, y, t_us, p, width, height)
    if len(packet) and not_before_us is not None and packet.t_us[0] < not_before_us:
        raise EventInputError(f"timestamps go backwards between pushes: {not_before_us} -> {packet.t_us[0]} us")
    return packet


def _packet_of_sensor_arrays(x, y, t_us, p, width: int, height: int) -> EventPacket | None:
    """The packet of contiguous arrays of the sensor's own dtypes (int16 pixels, int64 times, int8
    or bool polarity: the simulator's, the camera's and the recordings') from compiled loops, or
    None when the input is of other types or fails a check. The checks and conversions in numpy were about
    15 passes over the events (0.05 ms per 10 k events)."""
    arrays = (x, y, t_us, p)
    if not all(isinstance(a, np.ndarray) and a.ndim == 1 and a.flags.c_contiguous for a in arrays) or (x.dtype, y.dtype, t_us.dtype) != (_INT16, _INT16, _INT64):
        return None
    if p.dtype not in (_INT8, _BOOL) or not x.shape == y.shape == t_us.shape == p.shape:
        return None
    xs, ys, signed_p = np.empty_like(x), np.empty_like(y), np.empty(p.shape, np.int8)
    if not _copy_checked(x, y, t_us, p.view(np.int8), width, height, xs, ys, signed_p):
        return None
    return EventPacket(xs, ys, t_us, signed_p)


_INT16, _INT64, _INT8, _BOOL = (np.dtype(t) for t in (np.int16, np.int64, np.int8, np.bool_))


@numba.njit("b1(i2[::1], i2[::1], i8[::1], i1[::1], i8, i8, i2[::1], i2[::1], i1[::1])", cache=True, nogil=True)
def _copy_checked(x, y, t_us, p, width, height, xs, ys, signed_p) -> bool:
    """Copy the pixels into ``xs``, ``ys`` and the polarity as {-1, +1} into ``signed_p``;
    False if a pixel lies outside the sensor, a time goes backwards or the polarity is neither
    {0, 1} nor {-1, +1} (a bool's bytes are 0 / 1), as :func:`_checked_packet` would reject.
    One branch-free loop per check, which vectorises."""
    n = t_us.size
    if n == 0:
        return True
    x_low, x_high, y_low, y_high = x[0], x[0], y[0], y[0]
    for i in range(n):
        xs[i], ys[i] = x[i], y[i]
        x_low, x_high, y_low, y_high = min(x_low, x[i]), max(x_high, x[i]), min(y_low, y[i]), max(y_high, y[i])
    backwards = 0
    for i in range(1, n):
        backwards += t_us[i] < t_us[i - 1]
    p_low, p_high, zeros = p[0], p[0], 0
    for i in range(n):
        p_low, p_high, zeros = min(p_low, p[i]), max(p_high, p[i]), zeros + (p[i] == 0)
        signed_p[i] = 2 * np.int8(p[i] > 0) - 1
    polarity = (p_low >= 0 and p_high <= 1) or (p_low >= -1 and p_high <= 1 and zeros == 0)
    return x_low >= 0 and x_high < width and y_low >= 0 and y_high < height and backwards == 0 and polarity


def _checked_packet(x, y, t_us, p, width: int, height: int) -> EventPacket:
    """:func:`make_event_packet` for any input: numpy's checks, each with its own message."""
    xs = _integral("x", _as_1d("x", x, "iuf"))
    ys = _integral("y", _as_1d("y", y, "iuf"))
    ts = np.ascontiguousarray(_integral("t_us", _as_1d("t_us", t_us, "iuf")), dtype=np.int64)
    ps = _as_1d("p", p, "iufb")
    n = ts.shape[0]
    if not (xs.shape[0] == ys.shape[0] == ps.shape[0] == n):
        raise EventInputError(f"x, y, t_us, p must have the same length, got {xs.shape[0]}, {ys.shape[0]}, {n}, {ps.shape[0]}")
    if n:
        _check_range("x", xs, width)
        _check_range("y", ys, height)
    if n > 1:
        backwards = ts[1:] < ts[:-1]
        if backwards.any():
            first = int(np.argmax(backwards))
            raise EventInputError(f"timestamps go backwards at index {first + 1}: {ts[first]} -> {ts[first + 1]} us")
    return EventPacket(xs.astype(np.int16), ys.astype(np.int16), ts, _signed_polarity(ps))


def _signed_polarity(p: np.ndarray) -> np.ndarray:
    """p as int8 in {-1, +1}; {0, 1} maps 0 to -1."""
    if p.dtype != bool and p.size:
        low, high = p.min(), p.max()
        binary = low >= 0 and high <= 1
        signed = low >= -1 and high <= 1 and (binary or np.count_nonzero(p) == p.size)  # no zeros; no boolean temporary
        if not (binary or signed) or (p.dtype.kind == "f" and not np.all(np.abs(p) == np.round(np.abs(p)))):
            raise EventInputError(f"polarity must be in {{0, 1}} or {{-1, 1}}, got values in [{low}, {high}]")
    positive = np.greater(p, 0).view(np.int8)  # 0 / 1; 2 x - 1 in int8 (np.where is 30x slower here)
    signed_p = positive + positive
    signed_p -= 1
    return signed_p


@dataclass(frozen=True)
class ImuPacket:
    """IMU samples in the camera frame: t in microseconds, gyro in rad/s, accelerometer in m/s^2."""

    t_us: np.ndarray
    gyro: np.ndarray
    acc: np.ndarray


def make_imu_packet(t_us, gyro_rad_s, acc_m_s2, not_before_us: int | None = None) -> ImuPacket:
    """Validate IMU arrays: ``t_us`` (N,), ``gyro_rad_s`` and ``acc_m_s2`` (N, 3) (a single sample may be (3,))."""
    ts = _integral("imu t_us", _as_1d("imu t_us", np.atleast_1d(t_us), "iuf"))
    gyro = _vectors("gyro_rad_s", gyro_rad_s, ts.shape[0])
    acc = _vectors("acc_m_s2", acc_m_s2, ts.shape[0])
    if ts.shape[0] > 1 and np.any(np.diff(ts) < 0):
        raise EventInputError("IMU timestamps go backwards")
    if ts.shape[0] and not_before_us is not None and ts[0] < not_before_us:
        raise EventInputError(f"IMU timestamps go backwards between pushes: {not_before_us} -> {ts[0]} us")
    return ImuPacket(ts, gyro, acc)


def _vectors(name: str, values, n: int) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim == 1:
        array = array[None, :]
    if array.shape != (n, 3):
        raise EventInputError(f"{name} must have shape ({n}, 3), got {np.asarray(values).shape}")
    if not np.all(np.isfinite(array)):
        raise EventInputError(f"{name} contains NaN or infinite values")
    return array


def check_transform(name: str, transform) -> np.ndarray:
    """Return ``transform`` as a float 4x4 rigid transform, or raise if it is not one."""
    matrix = np.asarray(transform, dtype=float)
    if matrix.shape != (4, 4):
        raise EventInputError(f"{name} must be a 4x4 homogeneous transform, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise EventInputError(f"{name} contains NaN or infinite values")
    rotation = matrix[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-4) or np.linalg.det(rotation) < 0:
        raise EventInputError(f"{name} rotation block is not a proper rotation matrix")
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0]):
        raise EventInputError(f"{name} last row must be [0, 0, 0, 1], got {matrix[3].tolist()}")
    return matrix
