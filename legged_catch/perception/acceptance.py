"""Which trajectory fits may publish an impact estimate.

A fit from a few early detections, or from a short track whose depth noise exceeds the ball's
motion, can put the impact point tens or hundreds of metres away (or seconds in the future);
one such estimate stays in the median filter for many updates. A fit is therefore published,
and enters the median, only when it rests on enough inliers over a long enough time and its
impact is physically reachable: near the base and soon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AcceptanceConfig:
    """Gates on a fit before it is published.

    Defaults: the net reaches about 1 m from the base origin (net centre 0.5 m above it, targets
    +-0.8 m sideways); 3 m keeps every throw the robot could still step towards while it drops
    the wild early fits (tens of metres off). Throws of 5-15 m/s from about 4 m reach the robot
    within about 1 s, so 2 s bounds the time to impact.
    """

    min_inliers: int = 6
    min_span_s: float = 0.05  # time between the first and the last inlier
    max_impact_distance_m: float = 3.0  # from the base origin
    max_time_to_impact_s: float = 2.0  # from the throw's first detection; must also be positive
    # Early publication: a gravity refit with fewer or closer inliers is published when its own
    # covariance puts the impact point within early_max_impact_sigma_m (std, m). 0: off.
    # 0.1 m: chosen on 7 fast throws, judged on 9 others (docs/experiments/perception.md).
    early_min_inliers: int = 3
    early_min_span_s: float = 0.01
    early_max_impact_sigma_m: float = 0.1

    def __post_init__(self) -> None:
        if self.min_inliers < 2 or self.early_min_inliers < 2:
            raise ValueError(f"min_inliers and early_min_inliers must be >= 2 (a parabola needs two points), got {self.min_inliers}, {self.early_min_inliers}")
        for name in ("min_span_s", "max_impact_distance_m", "max_time_to_impact_s", "early_min_span_s", "early_max_impact_sigma_m"):
            value = getattr(self, name)
            if not value >= 0:  # also refuses NaN; inf switches the gate off
                raise ValueError(f"{name} must be a non-negative number, got {value}")


def rejection_reason(
    inlier_t_us: np.ndarray, impact_base: np.ndarray | None, time_to_impact_s: float | None, config: AcceptanceConfig,
    impact_sigma_m: float | None = None,
) -> str | None:
    """Why a fit must not be published (None: accept it).

    ``inlier_t_us``: times of the fit's inliers; ``impact_base``: its impact point in the base
    frame and ``time_to_impact_s`` its crossing time after the throw's first detection (None: it
    never crosses the plane). Counting from the first detection rather than from now keeps the
    fits made while the ball passes the robot. ``impact_sigma_m``: the impact's standard
    deviation by the fit's covariance (None: unknown), for the early gate.
    """
    inlier_t_us = np.asarray(inlier_t_us)
    span_s = float(inlier_t_us.max() - inlier_t_us.min()) * 1e-6 if inlier_t_us.size else 0.0
    early = (
        config.early_max_impact_sigma_m > 0 and impact_sigma_m is not None and impact_sigma_m <= config.early_max_impact_sigma_m
        and inlier_t_us.size >= config.early_min_inliers and span_s >= config.early_min_span_s
    )
    if not early and inlier_t_us.size < config.min_inliers:
        return f"{inlier_t_us.size} inliers < {config.min_inliers}"
    if not early and span_s < config.min_span_s:
        return f"inliers span {span_s:.3f} s < {config.min_span_s} s"
    if impact_base is None or time_to_impact_s is None:
        return "no crossing of the catching plane"
    distance = float(np.linalg.norm(impact_base))
    if not distance <= config.max_impact_distance_m:
        return f"impact {distance:.2f} m from the base > {config.max_impact_distance_m} m"
    if not 0.0 < time_to_impact_s <= config.max_time_to_impact_s:
        return f"time to impact {time_to_impact_s:.3f} s outside (0, {config.max_time_to_impact_s}] s"
    return None
