"""The landing net as a ring on the robot: a catch is the ball's centre passing through it.

The net is a disk of radius 0.15 m (paper: diameter 0.3 m) centred at ``centre_b`` in the base
frame, facing along the base x axis (the impact plane of the paper is spanned by gravity and
base y). The ball is caught when its centre crosses that plane, coming from the front, within
the radius of the centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NetRing:
    centre_b: tuple[float, float, float] = (0.0, 0.0, 0.5)
    radius: float = 0.15
    normal_b: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def _in_net_frame(self, T_world_base: np.ndarray, point_world: np.ndarray) -> np.ndarray:
        point_b = T_world_base[:3, :3].T @ (np.asarray(point_world) - T_world_base[:3, 3])
        return point_b - np.asarray(self.centre_b)

    def crossing(self, ball_before: np.ndarray, T_before: np.ndarray, ball_after: np.ndarray,
                 T_after: np.ndarray) -> float | None:
        """Distance from the net centre where the ball crossed the net plane front-to-back, else None."""
        normal = np.asarray(self.normal_b)
        before, after = self._in_net_frame(T_before, ball_before), self._in_net_frame(T_after, ball_after)
        height_before, height_after = before @ normal, after @ normal
        if not (height_before > 0 >= height_after):
            return None
        fraction = height_before / (height_before - height_after)
        point = before + fraction * (after - before)
        return float(np.linalg.norm(point - (point @ normal) * normal))
