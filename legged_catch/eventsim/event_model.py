"""The ESIM event model: per-pixel log-intensity crossings of a contrast threshold.

Each pixel keeps a reference log intensity; whenever the (linearly interpolated) log intensity
between two rendered samples moves a threshold C away from it, an event fires at the
interpolated crossing time and the reference moves by C. Thresholds differ per pixel (Gaussian
spread), a pixel stays silent for a refractory period after it fires, and background-activity
noise adds Poisson events. Pixels may be sampled at different times (the ball's neighbourhood
faster than the rest), since each pixel remembers its own last sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.eventsim.renderer import PixelRect
from legged_catch.eventsim.validation import require_non_negative, require_positive

EVENT_DTYPES = {"x": np.uint16, "y": np.uint16, "t": np.int64, "p": np.int8}


@dataclass(frozen=True)
class EventModelConfig:
    """Sensor parameters; defaults as v2e's (REFERENCE 7) and the DVXplorer's noise level."""

    contrast_threshold_pos: float = 0.2
    contrast_threshold_neg: float = 0.2
    threshold_std: float = 0.03  # per-pixel spread of both thresholds
    min_threshold: float = 0.05  # floor for the spread-out thresholds
    refractory_s: float = 0.5e-3
    log_eps: float = 1e-3  # L = log(eps + I), I the linear intensity in [0, 1]
    noise_rate_hz: float = 0.3  # background events per pixel per second
    # Hot pixels: a fixed random set of pixels that fire on their own at a high rate (real
    # sensors have a few per thousand); none by default.
    hot_pixel_fraction: float = 0.0
    hot_pixel_rate_hz: float = 50.0

    def __post_init__(self) -> None:
        for name in ("contrast_threshold_pos", "contrast_threshold_neg", "min_threshold", "log_eps"):
            require_positive(f"event model {name}", getattr(self, name))
        if not 0.0 <= self.hot_pixel_fraction <= 1.0:
            raise ValueError(f"event model hot_pixel_fraction must be in [0, 1], got {self.hot_pixel_fraction}")
        for name in ("threshold_std", "refractory_s", "noise_rate_hz", "hot_pixel_rate_hz"):
            require_non_negative(f"event model {name}", getattr(self, name))


@dataclass
class Events:
    """Events as parallel arrays: x, y (uint16 pixels), t (int64 microseconds), p (int8, +-1)."""

    x: np.ndarray
    y: np.ndarray
    t: np.ndarray
    p: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)


class EventModel:
    """Turns a stream of rendered intensity samples (full frames or rectangles) into events."""

    def __init__(self, config: EventModelConfig, width: int, height: int, rng: np.random.Generator):
        self.config = config
        self.width, self.height = width, height
        self._rng = rng
        shape = (height, width)
        self.threshold_pos = np.maximum(rng.normal(config.contrast_threshold_pos, config.threshold_std, shape), config.min_threshold)
        self.threshold_neg = np.maximum(rng.normal(config.contrast_threshold_neg, config.threshold_std, shape), config.min_threshold)
        self._reference = np.zeros(shape)
        self._last_log = np.zeros(shape)
        self._last_time = np.zeros(shape)
        self._last_event_time = np.full(shape, -np.inf)
        self._started = False
        self._chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self.sample_count = 0
        n_hot = int(round(config.hot_pixel_fraction * width * height))
        # Drawn only when asked for, so that the default sensor's random stream is unchanged.
        self.hot_pixels = rng.choice(width * height, n_hot, replace=False) if n_hot else np.zeros(0, dtype=np.int64)

    def log_intensity(self, intensity: np.ndarray) -> np.ndarray:
        """The sensor's log response to linear intensity."""
        return np.log(self.config.log_eps + np.asarray(intensity, dtype=np.float64))

    def start(self, time: float, intensity: np.ndarray) -> None:
        """Set every pixel's reference from a first full-frame sample."""
        if intensity.shape != (self.height, self.width):
            raise ValueError(f"the first sample must be a full {self.height}x{self.width} frame, got {intensity.shape}")
        self._reference[:] = self._last_log[:] = self.log_intensity(intensity)
        self._last_time[:] = time
        self._started = True

    def add_sample(self, time: float, intensity: np.ndarray, rect: PixelRect) -> None:
        """Fire the events between each pixel's previous sample and this one (intensity covers rect)."""
        if not self._started:
            raise RuntimeError("EventModel.start() must be given a full frame before add_sample()")
        u0, v0, u1, v1 = rect
        view = (slice(v0, v1), slice(u0, u1))
        if intensity.shape != (v1 - v0, u1 - u0):
            raise ValueError(f"intensity of shape {intensity.shape} does not match rect {rect}")
        if np.any(time < self._last_time[view]):
            raise ValueError(f"samples must arrive in time order; got t={time} after a later sample")
        self.sample_count += 1
        log_now = self.log_intensity(intensity)
        reference, last_log, last_time = self._reference[view], self._last_log[view], self._last_time[view]
        threshold_pos, threshold_neg = self.threshold_pos[view], self.threshold_neg[view]
        change = log_now - reference
        crossings = np.where(change > 0, np.floor(change / threshold_pos), np.floor(-change / threshold_neg))
        rows, cols = np.nonzero(crossings > 0)
        if rows.size:
            self._fire(rows, cols, crossings[rows, cols], change[rows, cols] > 0, time, log_now, view)
        last_log[:] = log_now
        last_time[:] = time

    def _fire(self, rows, cols, count, rising, time, log_now, view) -> None:
        """Emit the crossing events of the given pixels (view-relative indices), honouring the refractory period."""
        reference = self._reference[view]
        last_event = self._last_event_time[view]
        step = np.where(rising, self.threshold_pos[view][rows, cols], -self.threshold_neg[view][rows, cols])
        start_log = self._last_log[view][rows, cols]
        start_time = self._last_time[view][rows, cols]
        log_change = log_now[rows, cols] - start_log
        duration = time - start_time
        # Crossing k (1..count) sits at level reference + k * step; times are evenly spaced.
        first_time = start_time + (reference[rows, cols] + step - start_log) / log_change * duration
        spacing = step / log_change * duration
        refractory = self.config.refractory_s
        first_kept = np.maximum(1, np.ceil((last_event[rows, cols] + refractory - first_time) / np.maximum(spacing, 1e-300) - 1e-9) + 1)
        stride = np.maximum(1, np.ceil(refractory / np.maximum(spacing, 1e-300) - 1e-9))
        kept = np.where(first_kept <= count, np.floor((count - first_kept) / stride) + 1, 0).astype(np.int64)
        reference[rows, cols] += step * count
        fired = kept > 0
        if not fired.any():
            return
        kept, first_kept, stride = kept[fired], first_kept[fired], stride[fired]
        rows, cols, first_time, spacing, rising = rows[fired], cols[fired], first_time[fired], spacing[fired], rising[fired]
        last_event[rows, cols] = first_time + (first_kept - 1 + stride * (kept - 1)) * spacing
        pixel = np.repeat(np.arange(kept.size), kept)
        order_in_pixel = np.arange(pixel.size) - np.repeat(np.cumsum(kept) - kept, kept)
        index = first_kept[pixel] + stride[pixel] * order_in_pixel
        times = first_time[pixel] + (index - 1) * spacing[pixel]
        self._chunks.append(
            (
                (cols[pixel] + view[1].start).astype(np.uint16),
                (rows[pixel] + view[0].start).astype(np.uint16),
                times,
                np.where(rising[pixel], 1, -1).astype(np.int8),
            )
        )

    def background_noise(self, start: float, stop: float) -> None:
        """Add Poisson background-activity events (random polarity) and the hot pixels' events over [start, stop)."""
        if self.hot_pixels.size:
            counts = self._rng.poisson(self.config.hot_pixel_rate_hz * max(stop - start, 0.0), self.hot_pixels.size)
            pixel = np.repeat(self.hot_pixels, counts)
            self._chunks.append(
                (
                    (pixel % self.width).astype(np.uint16),
                    (pixel // self.width).astype(np.uint16),
                    self._rng.uniform(start, stop, pixel.size),
                    self._rng.choice(np.array([-1, 1], dtype=np.int8), pixel.size),
                )
            )
        expected = self.config.noise_rate_hz * self.width * self.height * max(stop - start, 0.0)
        count = self._rng.poisson(expected)
        self._chunks.append(
            (
                self._rng.integers(0, self.width, count).astype(np.uint16),
                self._rng.integers(0, self.height, count).astype(np.uint16),
                self._rng.uniform(start, stop, count),
                self._rng.choice(np.array([-1, 1], dtype=np.int8), count),
            )
        )

    def events(self) -> Events:
        """All events so far, sorted by time, with timestamps rounded to microseconds."""
        return rounded_in_time_order(*self._fired())

    def take_fired(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """x, y, t (seconds, not sorted) and p of the events fired since the last call, forgotten here: a live
        camera hands its events on as they become final instead of keeping the whole throw."""
        fired = self._fired()
        self._chunks.clear()
        return fired

    def _fired(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if not self._chunks:
            return tuple(np.zeros(0, dtype=dtype) for dtype in (np.uint16, np.uint16, np.float64, np.int8))
        return tuple(np.concatenate(parts) for parts in zip(*self._chunks))


def rounded_in_time_order(x: np.ndarray, y: np.ndarray, t_s: np.ndarray, p: np.ndarray) -> Events:
    """Events sorted by time (ties keep their order), with timestamps rounded to microseconds."""
    order = np.argsort(t_s, kind="stable")
    return Events(x[order], y[order], np.round(t_s[order] * 1e6).astype(np.int64), p[order])
