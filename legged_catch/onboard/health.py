"""Runner bookkeeping that goes into the log and the stats file: drops by reason and step timings."""

from __future__ import annotations

import logging
from collections import Counter, deque

import numpy as np

LOG = logging.getLogger("legged_catch.onboard")


class DropLog:
    """Counts dropped inputs by reason; logs the first ``verbose_first`` of each, then every ``every``-th."""

    def __init__(self, verbose_first: int = 10, every: int = 1000):
        self.counts: Counter[str] = Counter()
        self.verbose_first, self.every = verbose_first, every

    def drop(self, reason: str, detail: str = "") -> None:
        self.counts[reason] += 1
        n = self.counts[reason]
        if n <= self.verbose_first or n % self.every == 0:
            LOG.warning("dropped (%s, #%d): %s", reason, n, detail or reason)

    @property
    def total(self) -> int:
        return sum(self.counts.values())


class TimingStats:
    """Wall-clock durations of one kind of step; keeps the last ``window`` for percentiles."""

    def __init__(self, window: int = 10000):
        self.samples: deque[float] = deque(maxlen=window)
        self.count = 0

    def record(self, seconds: float) -> None:
        self.samples.append(seconds)
        self.count += 1

    def summary(self) -> dict[str, float]:
        if not self.samples:
            return {"count": 0}
        ms = np.asarray(self.samples) * 1e3
        return {"count": self.count, "mean_ms": float(ms.mean()), "p50_ms": float(np.percentile(ms, 50)),
                "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max())}
