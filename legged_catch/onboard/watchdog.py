"""Staleness of one input stream: the runner holds the nominal stance while an input is stale."""

from __future__ import annotations


class Watchdog:
    """Expired when nothing was fed for longer than ``timeout`` (same unit as the clock); starts expired."""

    def __init__(self, timeout: float):
        if not timeout > 0:
            raise ValueError(f"watchdog timeout must be > 0, got {timeout}")
        self.timeout = timeout
        self.last_fed: float | None = None

    def feed(self, now: float) -> None:
        self.last_fed = now

    def expired(self, now: float) -> bool:
        return self.last_fed is None or now - self.last_fed > self.timeout
