"""Frontend estimates wait for the frontend's compute time before the runner acts on them.

On the robot an update made from the events up to time t is known only once it has been computed,
t + compute time later (7-11 ms on one core here; the paper budgets 10 ms on the Orin). A runner in
lock-step with a simulator runs on the robot's clock, which stands still while the frontend
computes, so without this queue an estimate would act at the instant of its update.
"""

from __future__ import annotations

import argparse
from collections import deque
from dataclasses import dataclass

import numpy as np

MEASURED = "measured"  # the command line's word for: each update's own measured wall time


@dataclass(frozen=True)
class PendingEstimate:
    ready_t_us: int  # robot time the runner may act on it
    made_t_us: int  # robot time of the update (the newest events it saw)
    impact_point_base: np.ndarray | None
    time_to_impact_s: float | None
    num_detections: int | None
    transform_world_base: np.ndarray  # the base pose of the update's time


class EstimateDelay:
    """A first-in first-out queue of estimates, each held ``latency_s`` (None: its own compute time)."""

    def __init__(self, latency_s: float | None):
        if latency_s is not None and not (np.isfinite(latency_s) and latency_s >= 0):
            raise ValueError(f"estimate latency must be a non-negative time or None (measured), got {latency_s}")
        self.latency_s = latency_s
        self._queue: deque[PendingEstimate] = deque()

    def push(self, made_t_us: int, compute_s: float, impact_point_base: np.ndarray | None,
             time_to_impact_s: float | None, num_detections: int | None, transform_world_base: np.ndarray) -> None:
        latency_s = compute_s if self.latency_s is None else self.latency_s
        ready = made_t_us + int(round(latency_s * 1e6))
        # A later update is never ready before an earlier one: the frontend computes one update at a time.
        if self._queue:
            ready = max(ready, self._queue[-1].ready_t_us)
        self._queue.append(PendingEstimate(ready, made_t_us, impact_point_base, time_to_impact_s, num_detections,
                                           transform_world_base))

    def ready(self, now_us: int) -> list[PendingEstimate]:
        """The estimates whose time has come by ``now_us``, oldest first (taken out of the queue)."""
        out = []
        while self._queue and self._queue[0].ready_t_us <= now_us:
            out.append(self._queue.popleft())
        return out

    def clear(self) -> None:
        self._queue.clear()

    def __len__(self) -> int:
        return len(self._queue)


def parse_latency_ms(text: str) -> float | None:
    """A command-line latency: non-negative milliseconds, or 'measured' (returned as None). In seconds."""
    if text.lower() == MEASURED:
        return None
    try:
        milliseconds = float(text)
    except ValueError:
        milliseconds = float("nan")
    if not (np.isfinite(milliseconds) and milliseconds >= 0):
        raise argparse.ArgumentTypeError(f"expected non-negative milliseconds or '{MEASURED}', got {text!r}")
    return milliseconds / 1e3
