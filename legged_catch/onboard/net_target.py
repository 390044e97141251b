"""Which net position the policy is asked to reach: the nominal one, or a latched impact point.

Before a throw the target is the net's own nominal position (the policy stands still). Once the
frontend's median-filtered impact point has settled, i.e. ``latch_after_stable_updates``
consecutive updates each moved it by less than ``stability_tolerance_m``, the robot commits: the
point is latched in the *world* frame, so that the base-frame target the policy sees moves
correctly while the robot lunges, and it is released ``hold_after_impact_s`` after the
predicted impact. Early fits from a handful of detections jump by metres; waiting for the
median to settle trades a few frontend periods of latency for a usable target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.onboard.frames import to_frame, to_world


@dataclass(frozen=True)
class NetTargetConfig:
    latch_after_stable_updates: int = 3
    stability_tolerance_m: float = 0.05
    hold_after_impact_s: float = 1.0


class NetTargetSelector:
    def __init__(self, net_offset_b: np.ndarray, config: NetTargetConfig = NetTargetConfig()):
        if config.latch_after_stable_updates < 1 or not config.stability_tolerance_m > 0:
            raise ValueError(f"latch_after_stable_updates must be >= 1 and stability_tolerance_m > 0, got {config}")
        self.net_offset_b = np.asarray(net_offset_b, dtype=np.float64)
        self.config = config
        self.latched_world: np.ndarray | None = None
        self.latch_t_us: int | None = None
        self.release_t_us: int | None = None
        self.stable_updates = 0
        self._previous_point_b: np.ndarray | None = None
        self.latch_count = 0
        self.release_count = 0

    @property
    def latched(self) -> bool:
        return self.latched_world is not None

    def observe(self, t_us: int, impact_point_b: np.ndarray | None, time_to_impact_s: float | None,
                transform_world_base: np.ndarray) -> None:
        """Feed one frontend update (made at ``t_us`` with the base pose of that time)."""
        self._release_if_due(t_us)
        if self.latched:
            return
        usable = (impact_point_b is not None and time_to_impact_s is not None and time_to_impact_s > 0
                  and np.all(np.isfinite(impact_point_b)) and np.isfinite(time_to_impact_s))
        if not usable:
            self.stable_updates, self._previous_point_b = 0, None
            return
        point_b = np.asarray(impact_point_b, dtype=np.float64)
        settled = (self._previous_point_b is not None
                   and np.linalg.norm(point_b - self._previous_point_b) < self.config.stability_tolerance_m)
        self.stable_updates = self.stable_updates + 1 if settled else 0
        self._previous_point_b = point_b
        if self.stable_updates >= self.config.latch_after_stable_updates:
            self.latched_world = to_world(transform_world_base, np.asarray(impact_point_b, dtype=np.float64))
            self.latch_t_us = t_us
            self.release_t_us = t_us + int((time_to_impact_s + self.config.hold_after_impact_s) * 1e6)
            self.latch_count += 1

    def target_b(self, t_us: int, transform_world_base: np.ndarray) -> np.ndarray:
        self._release_if_due(t_us)
        if self.latched_world is None:
            return self.net_offset_b.copy()
        return to_frame(transform_world_base, self.latched_world)

    def _release_if_due(self, t_us: int) -> None:
        if self.release_t_us is not None and t_us >= self.release_t_us:
            self.latched_world, self.release_t_us = None, None
            self.stable_updates, self._previous_point_b = 0, None
            self.release_count += 1
