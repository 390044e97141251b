"""Motion-compensated mean-timestamp image T(x) and its normalisation rho (paper Sec. IV-A).

Each event's undistorted bearing is rotated by the camera's rotation from its time to the end
of the window and projected into the rectified image. Events of the static background then pile
up on the same pixels from the whole window (mean timestamp near the window's middle), while an
independently moving object leaves pixels whose mean timestamp is late, so
``rho = (T - mean(T)) / dT`` singles it out.

The window rolls by a few milliseconds per update, so :class:`TimestampImager` does each event's
work once: an event is rotated into the frame of an *anchor* camera pose when it arrives (one
rotation per batch of events, to first order per event for its offset from the batch's mid
time; the per-pixel undistortion a table lookup) and added to the
per-pixel sums of that frame, and subtracted again when it leaves the window (compiled loops,
event_kernels.py). An update then costs its new and expired events plus one pass over the box
of the occupied pixels (the sums normalised). The image
stays in the anchor frame, padded so that the view fits as the camera turns; the homography
``to_camera`` takes its pixels into the camera at the window's end. The anchor follows the
camera: when the camera has turned more than ``max_anchor_angle_rad`` from it, the window's
events are rotated into a new anchor (a whole window's work, rare).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.event_kernels import gather_in_box, normalise_window, project_and_add, remove_placed
from legged_catch.perception.events import EventInputError, EventPacket
from legged_catch.perception.noise import NoiseFilterConfig, neighbour_support

# angle_at(t_us (N,) int64) -> (N, 3) rotation vectors (rad, camera frame) of a cumulative
# rotation: the camera turns by angle_at(b) - angle_at(a) from time a to time b.
AngleTrack = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class TimestampImage:
    """Per-pixel mean timestamp as a fraction of the window (0 = window start, 1 = end; 0 where empty).

    Kept normalised because everything downstream wants it so: rho is ``T / dT - mean`` (one
    subtraction), thresholds on rho are thresholds on T / dT (:meth:`normalised_t_of_rho`), and
    the flow runs on T / dT. Empty pixels read as old (rho = -mean): smoothing then suppresses
    sparse background events and keeps the dense, recent footprint of a moving object.
    """

    normalised_t: np.ndarray  # (height, width) float32
    count: np.ndarray  # (height, width) float32 events per pixel (the imager's: valid until its next update)
    mean_of_occupied: float  # mean of normalised_t over the occupied pixels
    duration_s: float
    # Rectified pixels of this image -> rectified pixels of the camera at the window's end (3x3
    # homography): the image is drawn in the frame of an anchor pose of the camera.
    to_camera: np.ndarray = field(default_factory=lambda: np.eye(3))
    frame_id: int = 0  # images with the same id share their frame (their pixels are comparable)
    # (x0, y0, x1, y1), end exclusive: every occupied pixel lies in it (the whole-image passes
    # downstream need only this box); None: unknown, the whole image.
    box: tuple[int, int, int, int] | None = None

    @property
    def mean_t_s(self) -> np.ndarray:
        """T(x) in seconds since the window start (float32, 0 where empty)."""
        return self.normalised_t * np.float32(self.duration_s)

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


def rotation_matrix(rotation_vector: np.ndarray) -> np.ndarray:
    """3x3 rotation of a rotation vector (axis * angle, rad)."""
    matrix, _ = cv2.Rodrigues(np.asarray(rotation_vector, dtype=np.float64).reshape(3, 1))
    return matrix


@dataclass
class _Batch:
    """Events added together: their rotation is the batch's at its mid time, corrected to first
    order by the batch's mean rate for each event's offset from that time."""

    x: np.ndarray  # (N,) int16 sensor pixel column, kept for re-anchoring
    y: np.ndarray  # (N,) int16 sensor pixel row
    t_us: np.ndarray  # (N,) int64
    t_mid_us: int
    angle: np.ndarray  # (3,) cumulative rotation vector at t_mid_us
    rate: np.ndarray  # (3,) mean angular rate over the batch (rad/s)
    # In the current anchor's frame (set by TimestampImager._place_and_add): flat canvas pixel
    # (intp; the extra bin: outside), float32 seconds since the anchor (kept to be subtracted on
    # expiry) and the canvas box (x0, y0, x1, y1) that holds the batch's pixels.
    canvas_pixel: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.intp))
    seconds: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.float32))
    box: tuple[int, int, int, int] = (0, 0, 0, 0)

    def part(self, keep: np.ndarray | slice) -> "_Batch":
        """The events ``keep`` of this batch (its box kept: it still bounds them)."""
        return _Batch(self.x[keep], self.y[keep], self.t_us[keep], self.t_mid_us, self.angle, self.rate, self.canvas_pixel[keep], self.seconds[keep], self.box)


class TimestampImager:
    """The rolling window's motion-compensated timestamp image, updated by what is new.

    Feed events once with :meth:`add` (with the camera's cumulative rotation), then ask for the
    window ``(t_start, t_end]`` with :meth:`image`; events at or before ``t_start`` are forgotten.
    """

    def __init__(self, camera: CameraModel, max_anchor_angle_rad: float = 0.05, max_anchor_age_us: int = 1_000_000,
                 noise_filter: NoiseFilterConfig = NoiseFilterConfig(min_support=0)) -> None:
        if not 0 < max_anchor_angle_rad < 0.5:
            raise ValueError(f"max_anchor_angle_rad must be in (0, 0.5), got {max_anchor_angle_rad}")
        if max_anchor_age_us <= 0:
            raise ValueError(f"max_anchor_age_us must be positive, got {max_anchor_age_us}")
        self.camera = camera
        self.max_anchor_angle_rad = max_anchor_angle_rad
        self.max_anchor_age_us = max_anchor_age_us
        self.noise_filter = noise_filter
        self.n_rejected = 0  # new events the noise filter dropped, since the start
        # The anchor image is the rectified image padded by the farthest a pixel can move when the
        # camera turns by the largest angle: f * angle * (1 + r^2) at the image corner radius r.
        corners = np.array([[0.0, 0.0], [camera.width, camera.height], [0.0, camera.height], [camera.width, 0.0]])
        radius2 = float(np.max(((corners - [camera.cx, camera.cy]) / [camera.fx, camera.fy]) ** 2 @ [1.0, 1.0]))
        self.pad_px = int(math.ceil(max(camera.fx, camera.fy) * max_anchor_angle_rad * (1.0 + radius2))) + 2
        self._canvas_width = camera.width + 2 * self.pad_px
        self._canvas_height = camera.height + 2 * self.pad_px
        # The anchor's rectified image: the camera's pinhole, padded on every side.
        self.canvas_camera = CameraModel(self._canvas_width, self._canvas_height, camera.fx, camera.fy, camera.cx + self.pad_px, camera.cy + self.pad_px)
        # K built once (CameraModel.K makes a new array per call; two per update here)
        self._K, self._canvas_K = camera.K, self.canvas_camera.K
        self._canvas_K_inverse = np.linalg.inv(self._canvas_K)
        n_canvas = self._canvas_width * self._canvas_height
        self._bearings = np.ascontiguousarray(camera.normalised_lookup)  # undistorted normalised x, y per sensor pixel
        # float32 sums are exact for the counts; the times are seconds since the anchor, whose age
        # is bounded, so adding and removing them leaves errors far below a microsecond.
        # Per canvas pixel (+ one bin for outside): the sum of the times and the event count,
        # side by side so that adding or removing an event touches one cache line.
        self._sums_counts = np.zeros((n_canvas + 1, 2), dtype=np.float32)
        self._counts = self._sums_counts[:, 1]
        self._batches: deque[_Batch] = deque()
        self._anchor_angle = np.zeros(3)
        self._anchor_t_us = 0
        self.n_events = 0
        self._n_occupied = 0  # canvas pixels with at least one event

    def add(self, events: EventPacket, angle_at: AngleTrack) -> None:
        """Rotate ``events`` (newer than any added before) into the anchor frame and add them."""
        if len(events) == 0:
            return
        t = events.t_us
        first, mid, last = angle_at(np.array([t[0], (t[0] + t[-1]) // 2, t[-1]]))
        if self.n_events == 0:  # nothing to keep: anchor at these events' start
            self._set_anchor(int(t[0]), first)
        span_s = (t[-1] - t[0]) * 1e-6
        rate = (last - first) / span_s if span_s > 0 else np.zeros(3)
        # The kernels take contiguous int16 pixels and int64 times (make_event_packet's; a no-op then).
        x, y = np.ascontiguousarray(events.x, dtype=np.int16), np.ascontiguousarray(events.y, dtype=np.int16)
        batch = _Batch(x, y, np.ascontiguousarray(t, dtype=np.int64), int((t[0] + t[-1]) // 2), mid, rate)
        self._place_and_add(batch)
        if self.noise_filter.min_support > 0:
            batch = self._drop_isolated(batch)  # after all are added: they support each other
        if batch.t_us.size:
            self._batches.append(batch)

    def _drop_isolated(self, batch: _Batch) -> _Batch:
        """``batch`` without (and its sums without) the events the noise filter rejects."""
        support = neighbour_support(self._counts, batch.canvas_pixel, self._canvas_width)
        isolated = support < self.noise_filter.min_support
        if not isolated.any():
            return batch
        self._remove(batch.part(isolated))
        self.n_rejected += int(isolated.sum())
        return batch.part(~isolated)

    def image(self, t_start_us: int, t_end_us: int, angle_end: np.ndarray, reanchor: bool = False) -> TimestampImage:
        """T(x) of the events in ``(t_start_us, t_end_us]``, drawn in the anchor frame (the padded
        :attr:`canvas_camera`; ``to_camera`` maps it into the camera at ``t_end_us``, whose
        cumulative rotation is ``angle_end``); forgets the events at or before ``t_start_us``.
        ``reanchor`` moves the anchor to ``t_end_us`` first. Add only events up to ``t_end_us``.

        The image is not warped into the end camera: that would round every event's position a
        second time (measured: fewer and worse detections); boxes are mapped instead.
        """
        if t_end_us <= t_start_us:
            raise ValueError(f"window must have positive length, got [{t_start_us}, {t_end_us}] us")
        self._expire(t_start_us)
        duration_s = (t_end_us - t_start_us) * 1e-6
        angle_end = np.asarray(angle_end, dtype=float)
        turned = angle_end - self._anchor_angle
        if reanchor or math.sqrt(turned @ turned) > self.max_anchor_angle_rad or t_end_us - self._anchor_t_us > self.max_anchor_age_us:
            self._reanchor(t_end_us, angle_end)
            turned = np.zeros(3)
        shape = (self._canvas_height, self._canvas_width)
        box = self._occupied_box()
        normalised, counts = np.empty(shape, dtype=np.float32), self._counts[:-1].reshape(shape)
        total = normalise_window(self._sums_counts, (self._anchor_t_us - t_start_us) * 1e-6, 1.0 / duration_s, normalised, *box)
        occupied = self._n_occupied
        mean_of_image = total / occupied if occupied else 0.0
        # A ray of the anchor is R(turned) times itself in the end camera.
        to_camera = self._K @ rotation_matrix(turned).T @ self._canvas_K_inverse
        return TimestampImage(normalised, counts, mean_of_image, duration_s, to_camera, self._anchor_t_us, box)

    def events_in(self, x0: int, y0: int, x1: int, y1: int, since_us: int, stride: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The window's events after ``since_us`` (sensor x, y and t_us; as of the last :meth:`image`) in the
        sensor box x0 <= x < x1, y0 <= y < y1, oldest first; of each added batch only every ``stride``-th
        event is looked at (a sample spread evenly over time, for a caller that wants a few hundred)."""
        newer = []  # the batches with events after since_us, newest first
        for batch in reversed(self._batches):
            if batch.t_us[-1] <= since_us:
                break
            newer.append(batch)
        stride = max(int(stride), 1)
        room = sum(batch.t_us.size // stride + 1 for batch in newer)
        x, y, t = np.empty(room, np.int16), np.empty(room, np.int16), np.empty(room, np.int64)
        n = 0
        for batch in reversed(newer):
            n = gather_in_box(batch.x, batch.y, batch.t_us, x0, y0, x1, y1, since_us, stride, x, y, t, n)
        return x[:n], y[:n], t[:n]

    def _occupied_box(self) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1), end exclusive, that holds every event of the window (may be loose)."""
        if not self._batches:
            return 0, 0, 0, 0
        x0s, y0s, x1s, y1s = zip(*(batch.box for batch in self._batches))  # a few batches: plain Python
        x0, y0, x1, y1 = min(x0s), min(y0s), max(x1s), max(y1s)
        return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else (0, 0, 0, 0)

    def _place_and_add(self, batch: _Batch) -> None:
        """Set the batch's canvas pixels, times and box in the current anchor's frame, and add it.

        A ray seen at time b is R(angle_b - angle_anchor) times itself in the anchor camera; an
        event dt from the batch's mid time is first turned by rate * dt (first order)."""
        h = (self._canvas_K @ rotation_matrix(batch.angle - self._anchor_angle)).astype(np.float32)
        n = batch.t_us.size
        batch.canvas_pixel, batch.seconds = np.empty(n, dtype=np.intp), np.empty(n, dtype=np.float32)
        x0, y0, x1, y1, newly_occupied = project_and_add(
            batch.x, batch.y, batch.t_us, batch.t_mid_us, self._bearings, self.camera.width, batch.rate.astype(np.float32), h,
            self._anchor_t_us, self._canvas_width, self._canvas_height, self._sums_counts, batch.canvas_pixel, batch.seconds,
        )
        if newly_occupied < 0:
            raise EventInputError(f"events outside the {self.camera.width}x{self.camera.height} sensor (validate them with make_event_packet)")
        batch.box = (x0, y0, x1, y1)
        self.n_events += n
        self._n_occupied += newly_occupied

    def _remove(self, batch: _Batch) -> None:
        self._n_occupied -= remove_placed(batch.canvas_pixel, batch.seconds, self._sums_counts)
        self.n_events -= batch.t_us.size

    def _expire(self, t_start_us: int) -> None:
        while self._batches and self._batches[0].t_us[0] <= t_start_us:
            batch = self._batches[0]
            split = int(np.searchsorted(batch.t_us, t_start_us, side="right"))
            self._remove(batch.part(slice(None, split)))
            if split == batch.t_us.size:
                self._batches.popleft()
            else:
                self._batches[0] = batch.part(slice(split, None))

    def _set_anchor(self, t_us: int, angle: np.ndarray) -> None:
        self._anchor_t_us = t_us
        self._anchor_angle = np.asarray(angle, dtype=float).copy()

    def _reanchor(self, t_us: int, angle: np.ndarray) -> None:
        """Move the anchor to the camera at ``t_us`` and rotate the kept events into it."""
        self._sums_counts[:] = 0.0
        self.n_events = self._n_occupied = 0
        self._set_anchor(t_us, angle)
        for batch in self._batches:
            self._place_and_add(batch)


def constant_rate(gyro_rad_s: np.ndarray, t_ref_us: int) -> AngleTrack:
    """The cumulative rotation of a camera turning at the constant ``gyro_rad_s`` (zero at ``t_ref_us``)."""
    rate = np.asarray(gyro_rad_s, dtype=np.float64)
    return lambda t_us: (np.asarray(t_us, dtype=np.float64) - t_ref_us)[:, None] * 1e-6 * rate


def mean_timestamp_image(
    events: EventPacket,
    camera: CameraModel,
    gyro_rad_s: np.ndarray,
    t_start_us: int,
    t_end_us: int,
) -> TimestampImage:
    """T(x) of ``events`` in (t_start_us, t_end_us], compensated with the constant ``gyro_rad_s``.

    Pass a zero rate to get the uncompensated image. For a stream of windows keep one
    :class:`TimestampImager` instead, which adds each event once.
    """
    imager = TimestampImager(camera)
    imager.add(events, constant_rate(gyro_rad_s, t_end_us))
    canvas = imager.image(t_start_us, t_end_us, np.zeros(3), reanchor=True)  # the anchor is the end camera
    pad = imager.pad_px
    crop = (slice(pad, pad + camera.height), slice(pad, pad + camera.width))
    normalised, count = np.ascontiguousarray(canvas.normalised_t[crop]), canvas.count[crop].copy()
    occupied = cv2.countNonZero(count)
    mean_of_image = float(cv2.sumElems(normalised)[0] / occupied) if occupied else 0.0
    return TimestampImage(normalised, count, mean_of_image, canvas.duration_s)
