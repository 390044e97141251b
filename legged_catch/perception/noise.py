"""Sensor-noise filter for the new events of each update: isolated events are dropped.

Background activity (thermal and shot noise, 0.1-1 Hz per pixel: up to 300 kev/s at VGA) and
hot pixels fire alone, while a moving edge fires many neighbouring pixels within a few
milliseconds. An event is kept when its neighbourhood in the motion-compensated window, the
event's own pixel left out, already holds ``min_support`` events (the new ones included): the
window's per-pixel counts are there anyway (timestamp_image.py), so the test is a few lookups
per new event. A hot pixel has no support from its own events.

dv-processing's ``KNoiseFilter`` / ``FastDecayNoiseFilter`` run at 8-60 Mev/s on its own
``EventStore`` s, but numpy events reach one only through ``push_back`` (about 10 us per event,
measured), far too slow for a stream in numpy arrays; a source that delivers ``EventStore`` s
can filter before converting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoiseFilterConfig:
    """``min_support`` events in the 8 neighbouring pixels of the window keep an event (0: off).

    At 300 kev/s of uniform noise a 35 ms window holds 0.27 noise events per 8 pixels: 3 % of
    the noise events find 2 of them by chance, while an edge's pixels have many. Off by default:
    the frontend already copes with the simulated DVXplorer noise (150 kev/s: 16 / 16 throws with
    and without), while the filter thins the far, few-pixel ball and so worsened the latched
    targets of the live closed loop (28 -> 22 of 30 throws within 0.15 m,
    docs/experiments/closed_loop.md). 2 is the setting for a camera with many hot pixels.
    """

    min_support: int = 0

    def __post_init__(self) -> None:
        if self.min_support < 0:
            raise ValueError(f"min_support must be >= 0, got {self.min_support}")


def neighbour_support(counts: np.ndarray, pixel: np.ndarray, width: int) -> np.ndarray:
    """Events (float32) in the 8 neighbours of each flat ``pixel`` of the row-major ``counts``
    image of ``width`` columns (the last entry of ``counts``: a bin for pixels outside)."""
    last = counts.size - 1
    support = np.zeros(pixel.size, dtype=np.float32)
    for offset in (-width - 1, -width, -width + 1, -1, 1, width - 1, width, width + 1):
        neighbour = pixel + offset
        np.clip(neighbour, 0, last, out=neighbour)
        support += counts[neighbour]
    return support
