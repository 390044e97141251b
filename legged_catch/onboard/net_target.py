"""Which net position the policy is asked to reach: the nominal one, or a latched impact point.

Before a throw the target is the net's own nominal position (the policy stands still). Once the
frontend's median-filtered impact point has settled, i.e. ``latch_after_stable_updates``
consecutive updates that brought a new detection each moved it by less than
``stability_tolerance_m`` (a median that merely stands still between detections proves
nothing) and the predicted impact is less than ``stable_latch_within_s`` away (medians that look
settled earlier are often off, and waiting brings detections), or once the last plausible
estimate's impact is less than ``commit_time_to_impact_s`` away,
even if the frontend has lost the ball since (a late guess beats no manoeuvre: slow lobs leave
the camera's view early and the frontend then forgets the throw), the robot commits: the
point is latched in the *world* frame, so that the base-frame target the policy sees moves
correctly while the robot lunges, and it is released ``hold_after_impact_s`` after the
predicted impact (at most ``max_latched_s`` after the latch). Early fits from a handful of
detections jump by metres; waiting for the median to settle trades a few frontend periods of
latency for a usable target. Points farther than ``max_target_offset_m`` from the nominal net,
or impacts more than ``max_time_to_impact_s`` away, are not throws the robot can catch.
With ``refine_while_latched`` a median that has settled again on a newer estimate moves the latched
point, until the predicted impact is less than ``refine_until_s`` away; with ``refine_latched_within_s``
only for a throw latched less than that before its impact (a slow lob latched early keeps its point: in the
closed loop the refined targets of slow lobs ended farther from the truth than their latched points). With ``preview_before_latch``
a settled median still outside the window is the target already. Which of these a runner uses is
its strategy (target_strategies.py); docs/experiments/latch.md says how the default was chosen.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from legged_catch.onboard.frames import to_frame, to_world


@dataclass(frozen=True)
class NetTargetConfig:
    latch_after_stable_updates: int = 3
    stability_tolerance_m: float = 0.05
    commit_time_to_impact_s: float = 0.3
    hold_after_impact_s: float = 1.0
    max_latched_s: float = 2.0
    max_target_offset_m: float = 1.0  # training sampled targets within (0.3, 0.8, 0.15) m of the net
    max_time_to_impact_s: float = 2.0  # a 5 m/s throw from 4 m arrives within a second
    refine_while_latched: bool = False  # True: a median that settles again moves the latched point...
    refine_until_s: float = 0.15  # ...until the predicted impact is less than this away (then it stays)
    # With refine_while_latched: refine only a throw latched less than this before its predicted impact (a fast
    # throw, latched on few detections); one latched earlier keeps its point (None: refine every throw).
    refine_latched_within_s: float | None = None
    # A settled median latches only once the impact is this near (None: at any time, the rule before
    # the window); the commit above still latches later. Chosen on recorded throws (docs/experiments/latch.md).
    stable_latch_within_s: float | None = 0.4
    # True: a settled median that is not yet latched (outside the window above) is already the target,
    # following the median until the latch: a slow policy starts moving earlier.
    preview_before_latch: bool = False


def parse_optional_seconds(text: str) -> float | None:
    """A command-line value for ``stable_latch_within_s``: positive seconds, or 'none' for no window.

    Raises argparse's ArgumentTypeError, so that the error names the flag and says what it expects.
    """
    if text.lower() == "none":
        return None
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not seconds > 0:
        raise argparse.ArgumentTypeError(f"expected positive seconds or 'none', got {text!r}")
    return seconds


def _check_optional_seconds(name: str, seconds: float | None) -> None:
    if seconds is not None and not seconds > 0:
        raise ValueError(f"{name} must be positive or None, got {seconds}")


def _sooner_than(time_left_us: int, limit_s: float | None) -> bool:
    """Whether ``time_left_us`` is under ``limit_s`` (None: no limit)."""
    return limit_s is None or time_left_us < limit_s * 1e6


class NetTargetSelector:
    def __init__(self, net_offset_b: np.ndarray, config: NetTargetConfig = NetTargetConfig()):
        if config.latch_after_stable_updates < 1 or not config.stability_tolerance_m > 0:
            raise ValueError(f"latch_after_stable_updates must be >= 1 and stability_tolerance_m > 0, got {config}")
        _check_optional_seconds("stable_latch_within_s", config.stable_latch_within_s)
        if not (np.isfinite(config.refine_until_s) and config.refine_until_s >= 0):
            raise ValueError(f"refine_until_s must be a non-negative time, got {config.refine_until_s}")
        _check_optional_seconds("refine_latched_within_s", config.refine_latched_within_s)
        self.net_offset_b = np.asarray(net_offset_b, dtype=np.float64)
        self.config = config
        self.latched_world: np.ndarray | None = None
        self.latch_t_us: int | None = None
        self.latched_impact_t_us: int | None = None
        self.release_t_us: int | None = None
        self.refining = False  # whether the latched point may still move (refine_while_latched, and latched in time)
        self.stable_updates = 0
        self.preview_world: np.ndarray | None = None
        self._previous_point_w: np.ndarray | None = None
        self._previous_detections: int | None = None
        self._candidate: tuple[np.ndarray, int] | None = None  # (impact point in the world, impact time)
        self.latch_count = 0
        self.release_count = 0
        self.refine_count = 0

    @property
    def latched(self) -> bool:
        return self.latched_world is not None

    def _usable(self, impact_point_b: np.ndarray | None, time_to_impact_s: float | None) -> bool:
        if impact_point_b is None or time_to_impact_s is None:
            return False
        point_b = np.asarray(impact_point_b, dtype=np.float64)
        return bool(np.all(np.isfinite(point_b)) and 0 < time_to_impact_s < self.config.max_time_to_impact_s
                    and np.linalg.norm(point_b - self.net_offset_b) < self.config.max_target_offset_m)

    def observe(self, t_us: int, impact_point_b: np.ndarray | None, time_to_impact_s: float | None,
                num_detections: int | None, transform_world_base: np.ndarray) -> None:
        """Feed one frontend update (made at ``t_us`` with the base pose of that time).

        ``num_detections``: how many ball detections the frontend holds for this throw (None when
        the estimator does not say; then every update counts as new).
        """
        self._release_if_due(t_us)
        if self.latched and not self.refining:
            return
        if self._usable(impact_point_b, time_to_impact_s):
            # Kept and compared in the world frame: it stays valid if the frontend later loses the ball,
            # and a base that lunges does not make a moving estimate look settled.
            point_w = to_world(transform_world_base, np.asarray(impact_point_b, dtype=np.float64))
            self._candidate = (point_w, t_us + int(time_to_impact_s * 1e6))
            if num_detections is None or num_detections != self._previous_detections:
                # Only a new detection can show that the median has settled.
                self._previous_detections = num_detections
                moved_little = (self._previous_point_w is not None
                                and np.linalg.norm(point_w - self._previous_point_w) < self.config.stability_tolerance_m)
                self.stable_updates = self.stable_updates + 1 if moved_little else 0
                self._previous_point_w = point_w
        else:
            self.stable_updates, self._previous_point_w, self._previous_detections = 0, None, None
        if self._candidate is None:
            return
        point_world, impact_t_us = self._candidate
        settled = self.stable_updates >= self.config.latch_after_stable_updates
        if impact_t_us <= t_us:
            self._candidate, self.preview_world = None, None  # that ball has passed
        elif self.latched:
            if (settled and not np.array_equal(point_world, self.latched_world)
                    and impact_t_us - t_us >= self.config.refine_until_s * 1e6):
                self._refine(point_world, impact_t_us)
        elif ((settled and self._stable_latch_allowed(impact_t_us - t_us))
              or impact_t_us - t_us < self.config.commit_time_to_impact_s * 1e6):
            self._latch(t_us, point_world, impact_t_us)
        elif self.config.preview_before_latch and settled:
            self.preview_world = point_world

    def _stable_latch_allowed(self, time_left_us: int) -> bool:
        """Early medians that merely look settled are often off; more detections come by waiting."""
        return _sooner_than(time_left_us, self.config.stable_latch_within_s)

    def _latch(self, t_us: int, point_world: np.ndarray, impact_t_us: int) -> None:
        self.latched_world, self.latch_t_us, self.preview_world = point_world, t_us, None
        self.latched_impact_t_us = impact_t_us
        self.release_t_us = self._release_time(impact_t_us)
        self.refining = self.config.refine_while_latched and _sooner_than(impact_t_us - t_us, self.config.refine_latched_within_s)
        self.latch_count += 1

    def _refine(self, point_world: np.ndarray, impact_t_us: int) -> None:
        self.latched_world, self.latched_impact_t_us = point_world, impact_t_us
        self.release_t_us = self._release_time(impact_t_us)
        self.refine_count += 1

    def _release_time(self, impact_t_us: int) -> int:
        """``hold_after_impact_s`` after the impact, at most ``max_latched_s`` after the latch."""
        hold_us = min(impact_t_us - self.latch_t_us + self.config.hold_after_impact_s * 1e6,
                      self.config.max_latched_s * 1e6)
        return self.latch_t_us + int(hold_us)

    def target_b(self, t_us: int, transform_world_base: np.ndarray) -> np.ndarray:
        self._release_if_due(t_us)
        point_world = self.latched_world if self.latched_world is not None else self.preview_world
        if point_world is None:
            return self.net_offset_b.copy()
        return to_frame(transform_world_base, point_world)

    def time_to_impact_s(self, t_us: int) -> float:
        """Seconds until the impact at the point ``target_b`` gives (0 once it is due); inf while the
        target is the nominal net, i.e. no ball: what policies that observe the time to impact trained on."""
        self._release_if_due(t_us)
        if self.latched_world is not None:
            impact_t_us = self.latched_impact_t_us
        elif self.preview_world is not None and self._candidate is not None:
            impact_t_us = self._candidate[1]
        else:
            return math.inf
        return max(impact_t_us - t_us, 0) / 1e6

    def _release_if_due(self, t_us: int) -> None:
        if self.release_t_us is not None and t_us >= self.release_t_us:
            self.latched_world, self.release_t_us, self.latched_impact_t_us, self.refining = None, None, None, False
            self._forget_estimates()
            self.release_count += 1

    def _forget_estimates(self) -> None:
        self.stable_updates, self._previous_point_w, self._previous_detections = 0, None, None
        self._candidate, self.preview_world = None, None
