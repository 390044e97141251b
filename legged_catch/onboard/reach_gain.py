"""A gain on the last part of the reach: the policy is asked for a point beyond the target.

The shipped tracker slows as the net nears a target and comes to rest a few centimetres short
(docs/experiments/training.md), and a catch needs the net within the ring's radius at the impact.
So once the net is within ``within_m`` of the target (sideways, in the base frame), the runner asks
the policy for the point ``gain`` times as far from the net as the target: a proportional outer loop
around the learned tracker. Farther out the target goes as it is (a point far beyond it would be outside
what the policy trained on); the height stays as it is (the legs cannot lift the net, and crouching
harder topples the robot). ``max_offset_m`` bounds how far from the net the asked point can be.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ReachGainConfig:
    gain: float = 1.0        # 1: the target as it is
    within_m: float = 0.35   # sideways distance from the net below which the gain acts
    max_offset_m: float = 0.9  # training drew targets up to 0.8 m sideways of the net

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gain) and self.gain >= 1.0):
            raise ValueError(f"reach gain must be a finite number >= 1, got {self.gain}")
        if not (self.within_m > 0 and self.max_offset_m > 0 and math.isfinite(self.within_m + self.max_offset_m)):
            raise ValueError(f"within_m and max_offset_m must be positive metres, got {self.within_m}, {self.max_offset_m}")


def commanded_target_b(target_b: np.ndarray, net_b: np.ndarray, config: ReachGainConfig) -> np.ndarray:
    """The base-frame point the policy is asked to reach for ``target_b``, with the net at ``net_b``."""
    commanded = np.array(target_b, dtype=np.float64)
    sideways = commanded[:2] - net_b[:2]
    distance = math.hypot(sideways[0], sideways[1])
    if config.gain == 1.0 or distance >= config.within_m:
        return commanded
    asked = config.gain * sideways
    asked_distance = config.gain * distance
    if asked_distance > config.max_offset_m:
        asked *= config.max_offset_m / asked_distance
    commanded[:2] = net_b[:2] + asked
    return commanded
