"""Which net position the policy is asked to reach: the nominal one, or a latched impact point.

Before a throw the target is the net's own nominal position (the policy stands still). Once the
frontend's median-filtered impact point has been available for ``latch_after_estimates``
consecutive updates the robot commits: the point is latched in the *world* frame, so that the
base-frame target the policy sees moves correctly while the robot lunges, and it is released
``hold_after_impact_s`` after the predicted impact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from legged_catch.onboard.frames import to_frame, to_world


@dataclass(frozen=True)
class NetTargetConfig:
    latch_after_estimates: int = 3
    hold_after_impact_s: float = 1.0


class NetTargetSelector:
    def __init__(self, net_offset_b: np.ndarray, config: NetTargetConfig = NetTargetConfig()):
        if config.latch_after_estimates < 1:
            raise ValueError(f"latch_after_estimates must be >= 1, got {config.latch_after_estimates}")
        self.net_offset_b = np.asarray(net_offset_b, dtype=np.float64)
        self.config = config
        self.latched_world: np.ndarray | None = None
        self.latch_t_us: int | None = None
        self.release_t_us: int | None = None
        self.consecutive = 0
        self.latch_count = 0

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
        self.consecutive = self.consecutive + 1 if usable else 0
        if self.consecutive >= self.config.latch_after_estimates:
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
            self.latched_world, self.release_t_us, self.consecutive = None, None, 0
