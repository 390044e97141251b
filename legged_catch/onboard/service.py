"""The runner's network loop: receive, answer, and hold the stance when the robot goes silent."""

from __future__ import annotations

import time
from typing import Callable

from legged_catch.onboard.event_feed import EventFeed
from legged_catch.onboard.runner import OnboardRunner
from legged_catch.onboard.transport import UdpEndpoint
from legged_catch.onboard.watchdog import Watchdog

POLL_S = 0.002


def serve(runner: OnboardRunner, endpoint: UdpEndpoint, state_timeout_s: float = 0.1,
          duration_s: float | None = None, should_stop: Callable[[], bool] = lambda: False,
          feed: EventFeed | None = None) -> None:
    """Run until ``duration_s`` (wall clock) has passed or ``should_stop()`` says so.

    While no robot state has arrived for ``state_timeout_s`` (after the first one), the nominal
    stance is sent at the control rate, so the robot never keeps executing an old lunge. With a
    ``feed``, events and IMU are read from a live source between datagrams, stamped with the
    robot's time now (its last state's time plus the wall time since that state came).
    """
    state_watchdog = Watchdog(state_timeout_s)
    control_dt = runner.metadata.control_dt
    started = time.monotonic()
    last_hold = -float("inf")
    while not should_stop() and (duration_s is None or time.monotonic() - started < duration_s):
        for datagram in endpoint.receive(POLL_S):
            states_before = runner.received["RobotState"]
            answer = runner.handle(datagram)
            if runner.received["RobotState"] != states_before:
                state_watchdog.feed(time.monotonic())
            if answer is not None:
                endpoint.send(answer)
        now = time.monotonic()
        if feed is not None:
            feed.pump(None if state_watchdog.last_fed is None
                      else runner.last_state_t_us + int((now - state_watchdog.last_fed) * 1e6))
        if state_watchdog.last_fed is not None and state_watchdog.expired(now) and now - last_hold >= control_dt:
            endpoint.send(runner.hold_stance(runner.last_state_t_us or 0, "state_timeout"))
            last_hold = now
