"""Time-indexed sensor buffers: the rolling event window, IMU samples and camera/base poses.

Events arrive in packets of any size; the buffer keeps them as a list of validated chunks and
only concatenates what a window needs, dropping what no later window can use.
"""

from __future__ import annotations

import bisect

import cv2
import numba
import numpy as np

from legged_catch.perception.events import EventInputError, EventPacket, ImuPacket


class EventBuffer:
    """Rolling buffer of time-ordered event packets."""

    def __init__(self) -> None:
        self._chunks: list[EventPacket] = []
        self.last_t_us: int | None = None  # newest event ever appended (kept when dropped)

    def append(self, packet: EventPacket) -> None:
        if len(packet):
            self._chunks.append(packet)
            self.last_t_us = int(packet.t_us[-1])

    def window(self, t_start_us: int, t_end_us: int) -> EventPacket:
        """Events with t_start_us < t <= t_end_us."""
        pieces = []
        for chunk in self._chunks:
            if chunk.t_us[-1] <= t_start_us or chunk.t_us[0] > t_end_us:
                continue
            lo, hi = np.searchsorted(chunk.t_us, [t_start_us, t_end_us], side="right")
            pieces.append(chunk.slice(lo, hi))
        if not pieces:
            empty = np.zeros(0, dtype=np.int16)
            return EventPacket(empty, empty, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int8))
        return EventPacket.concatenate(pieces)

    def drop_before(self, t_us: int) -> None:
        """Forget the chunks whose events are all at or before ``t_us``."""
        self._chunks = [chunk for chunk in self._chunks if chunk.t_us[-1] > t_us]


class ImuBuffer:
    """Gyro samples (camera frame): the mean rate over an event window, and the camera's
    cumulative rotation (the integral of the rate) for motion compensation."""

    def __init__(self, history_us: int) -> None:
        self._history_us = history_us
        self._t = np.zeros(0, dtype=np.int64)
        self._gyro = np.zeros((0, 3))
        self._angle = np.zeros((0, 3))  # integral of the rate since the first sample (trapezoids)
        self._t_float = np.zeros(0)  # the times as angle_at interpolates them: converted once per packet
        self.last_t_us: int | None = None

    def append(self, packet: ImuPacket) -> None:
        if packet.t_us.size == 0:
            return
        self._t, self._gyro, self._angle, self._t_float = _appended(
            self._t, self._gyro, self._angle, np.ascontiguousarray(packet.t_us, np.int64),  # int64 whatever the packet's integers
            np.ascontiguousarray(packet.gyro, np.float64), self._history_us,
        )
        self.last_t_us = int(self._t[-1])

    def mean_gyro(self, t_start_us: int, t_end_us: int) -> np.ndarray:
        """Mean rate of the samples in the window; the nearest sample if none; zero without IMU."""
        if self._t.size == 0:
            return np.zeros(3)
        mean = np.empty(3)
        _mean_rate(self._t, self._gyro, t_start_us, t_end_us, mean)
        return mean

    def turn_to(self, t_us: np.ndarray, t_end_us: int) -> np.ndarray:
        """(N, 3) rotation vectors that turn the camera at each of ``t_us`` (int) into the camera at ``t_end_us``
        (to first order): ``angle_at(t_us) - angle_at([t_end_us])`` in one compiled pass."""
        t = np.ascontiguousarray(t_us, dtype=np.int64).ravel()
        if self._t.size == 0:
            return np.zeros((t.size, 3))
        turn = np.empty((t.size, 3))
        _turns_to(t, int(t_end_us), self._t_float, self._angle, self._gyro, turn)
        return turn

    def angle_at(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 3) cumulative rotation vectors at ``t_us``: interpolated between samples, extended
        with the first / last rate outside them; zero without IMU. Differences of two are the
        camera's rotation between the two times (to first order in the turn)."""
        t = np.asarray(t_us, dtype=np.float64)
        if self._t.size == 0:
            return np.zeros((t.size, 3))
        angle = np.empty((t.size, 3))
        _angles_at(np.ascontiguousarray(t.ravel()), self._t_float, self._angle, self._gyro, angle)
        return angle


# Compiled (or loaded from numba's cache) at import: in numpy an append was some 15 calls (57 us per pushed sample
# here, every update of the onboard runner).
@numba.njit("Tuple((i8[::1], f8[:, ::1], f8[:, ::1], f8[::1]))(i8[::1], f8[:, ::1], f8[:, ::1], i8[::1], f8[:, ::1], i8)", cache=True, nogil=True)
def _appended(t: np.ndarray, gyro: np.ndarray, angle: np.ndarray, new_t: np.ndarray, new_gyro: np.ndarray,
              history_us: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:meth:`ImuBuffer.append`: the samples ``t``, ``gyro`` and their ``angle`` (the trapezoids' integral, continued
    from the last kept sample; none: from zero) with the new ones appended, then only those after the newest time
    less ``history_us`` (and the newest), and the kept times as float64. Each angle is the last kept one plus the
    running sum of the new trapezoids, as numpy's ``previous + cumsum(steps)`` adds them."""
    old, n = t.size, new_t.size
    all_t, all_gyro, all_angle = np.empty(old + n, np.int64), np.empty((old + n, 3)), np.empty((old + n, 3))
    all_t[:old], all_gyro[:old], all_angle[:old] = t, gyro, angle
    all_t[old:], all_gyro[old:] = new_t, new_gyro
    running = np.zeros(3)
    first = max(old - 1, 0)  # the trapezoids start at the last kept sample, or at the first new one (from zero)
    if not old:
        all_angle[0] = 0.0
    previous = all_angle[first].copy()
    for i in range(first + 1, old + n):
        dt = (all_t[i] - all_t[i - 1]) * 1e-6
        for k in range(3):
            running[k] += 0.5 * (all_gyro[i, k] + all_gyro[i - 1, k]) * dt
            all_angle[i, k] = previous[k] + running[k]
    start = min(np.searchsorted(all_t, all_t[-1] - history_us, side="right"), old + n - 1)
    kept_t = all_t[start:].copy()
    return kept_t, all_gyro[start:].copy(), all_angle[start:].copy(), kept_t.astype(np.float64)


# Compiled (or loaded from numba's cache) at import: searchsorted of a tuple, the slice's sum and the
# division were 0.02-0.03 ms an update in the frontend (cold), a few us compiled.
@numba.njit("void(i8[::1], f8[:, ::1], i8, i8, f8[::1])", cache=True, nogil=True)
def _mean_rate(t: np.ndarray, gyro: np.ndarray, t_start_us: int, t_end_us: int, out: np.ndarray) -> None:
    """:meth:`ImuBuffer.mean_gyro` (``out`` (3,)) for samples at the sorted times ``t`` (at least
    one), bit for bit as in numpy: the rows of the window (t_start, t_end] added in turn (numpy's
    sum over axis 0) and divided by their count, else the sample nearest t_end (the first of equals)."""
    first, stop = np.searchsorted(t, t_start_us, side="right"), np.searchsorted(t, t_end_us, side="right")
    if stop > first:
        out[:] = gyro[first]
        for i in range(first + 1, stop):
            for k in range(3):
                out[k] += gyro[i, k]
        for k in range(3):
            out[k] /= stop - first
        return
    nearest = 0
    for i in range(1, t.size):
        if abs(t[i] - t_end_us) < abs(t[nearest] - t_end_us):
            nearest = i
    out[:] = gyro[nearest]


@numba.njit(cache=True, nogil=True, inline="always")
def _angle_into(x: float, samples: np.ndarray, angles: np.ndarray, gyro: np.ndarray, out: np.ndarray) -> None:
    """The cumulative rotation (``out`` (3,)) at the finite time ``x`` (:func:`_angles_at`)."""
    last = samples.size - 1
    j = np.searchsorted(samples, x, side="right") - 1
    for k in range(3):
        if j < 0:
            out[k] = angles[0, k] + (x - samples[0]) * 1e-6 * gyro[0, k]
        elif j >= last or samples[j] == x:
            out[k] = angles[j, k]
            if x > samples[last]:
                out[k] += (x - samples[last]) * 1e-6 * gyro[last, k]
        else:
            slope = (angles[j + 1, k] - angles[j, k]) / (samples[j + 1] - samples[j])
            value = slope * (x - samples[j]) + angles[j, k]
            if np.isnan(value):
                value = slope * (x - samples[j + 1]) + angles[j + 1, k]
                if np.isnan(value) and angles[j, k] == angles[j + 1, k]:
                    value = angles[j, k]
            out[k] = value


@numba.njit("void(f8[::1], f8[::1], f8[:, ::1], f8[:, ::1], f8[:, ::1])", cache=True, nogil=True)
def _angles_at(t: np.ndarray, samples: np.ndarray, angles: np.ndarray, gyro: np.ndarray, out: np.ndarray) -> None:
    """:meth:`ImuBuffer.angle_at` (``out`` (N, 3)) for finite times ``t``, bit for bit as it was
    in numpy (three np.interp calls and masks: about 10 us per query): inside the samples numpy's
    interpolation (the last sample at or before t; its slope, formula and NaN fallback), outside
    them the end angle plus the end rate times the time beyond it."""
    for i in range(t.size):
        _angle_into(t[i], samples, angles, gyro, out[i])


@numba.njit("void(i8[::1], i8, f8[::1], f8[:, ::1], f8[:, ::1], f8[:, ::1])", cache=True, nogil=True)
def _turns_to(t: np.ndarray, t_end: int, samples: np.ndarray, angles: np.ndarray, gyro: np.ndarray, out: np.ndarray) -> None:
    """:meth:`ImuBuffer.turn_to` (``out`` (N, 3)): the angle at each time less the angle at ``t_end``."""
    end = np.empty(3)
    _angle_into(np.float64(t_end), samples, angles, gyro, end)
    for i in range(t.size):
        _angle_into(np.float64(t[i]), samples, angles, gyro, out[i])
        for k in range(3):
            out[i, k] -= end[k]


def interpolate_transform(T_a: np.ndarray, T_b: np.ndarray, alpha: float) -> np.ndarray:
    """Rigid transform a fraction ``alpha`` of the way from T_a to T_b (geodesic in rotation)."""
    relative, _ = cv2.Rodrigues(T_a[:3, :3].T @ T_b[:3, :3])
    rotation, _ = cv2.Rodrigues(alpha * relative)
    out = np.eye(4)
    out[:3, :3] = T_a[:3, :3] @ rotation
    out[:3, 3] = (1.0 - alpha) * T_a[:3, 3] + alpha * T_b[:3, 3]
    return out


class PoseBuffer:
    """Time-stamped (T_world_camera, T_world_base) pairs, interpolated at query times."""

    def __init__(self, history_us: int) -> None:
        self._history_us = history_us
        self._t: list[int] = []
        self._camera: list[np.ndarray] = []
        self._base: list[np.ndarray] = []

    @property
    def last_t_us(self) -> int | None:
        return self._t[-1] if self._t else None

    def append(self, t_us: int, T_world_camera: np.ndarray, T_world_base: np.ndarray) -> None:
        self._t.append(int(t_us))
        self._camera.append(T_world_camera)
        self._base.append(T_world_base)
        while len(self._t) > 2 and self._t[1] < self._t[-1] - self._history_us:
            del self._t[0], self._camera[0], self._base[0]

    def at(self, t_us: int) -> tuple[np.ndarray, np.ndarray]:
        """(T_world_camera, T_world_base) at ``t_us``: interpolated inside, held outside the samples."""
        if not self._t:
            raise EventInputError("no pose yet: call push_pose(t_us, T_world_camera, T_world_base) before update")
        k = bisect.bisect_right(self._t, t_us)  # np.searchsorted(side="right") without converting the list
        if k == 0:
            return self._camera[0], self._base[0]
        if k == len(self._t):
            return self._camera[-1], self._base[-1]
        t_a, t_b = self._t[k - 1], self._t[k]
        alpha = (t_us - t_a) / (t_b - t_a)
        return (
            interpolate_transform(self._camera[k - 1], self._camera[k], alpha),
            interpolate_transform(self._base[k - 1], self._base[k], alpha),
        )
