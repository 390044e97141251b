"""Ballistic throws at the robot's net: aiming, sampling (paper Sec. V ranges) and the exact flight.

A throw is held still at its release point until ``release_time``, then flies without drag:
p(t) = p0 + v0 (t - t_r) + g (t - t_r)^2 / 2, spinning at a constant rate (for texture motion).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.validation import require_non_negative, require_positive, require_range, require_shape

GRAVITY = 9.81


@dataclass(frozen=True)
class ThrowConfig:
    """Ranges the throws are drawn from: 5-15 m/s from about 4 m, within 0.6 m of the net, 90 +- 15 deg."""

    speed_range: tuple[float, float] = (5.0, 15.0)  # m/s at release
    deviation_max: float = 0.6  # m, radius of the disk of aim points around the net centre
    # m; None: the whole disk. Else only its band |vertical offset| <= this: the paper's 0.6 m working
    # range is sideways lunging, and the net reaches about +-0.15 m up and down (the trained target range).
    vertical_max: float | None = None
    distance_range: tuple[float, float] = (3.5, 4.5)  # m, horizontal release distance to the aim point
    release_height_range: tuple[float, float] = (1.2, 1.8)  # m above the floor
    azimuth_range_deg: tuple[float, float] = (-15.0, 15.0)  # incidence off the robot's x axis
    net_center_in_base: tuple[float, float, float] = (0.0, 0.0, 0.5)  # paper: net 0.5 m above base
    release_time: float = 0.1  # s of recording before the release
    reach_margin: float = 0.95  # slow throws start at most this fraction of their maximum range away
    spin_range: tuple[float, float] = (0.0, 30.0)  # rad/s about a random axis

    def __post_init__(self) -> None:
        require_range("throw speed_range", self.speed_range, minimum=1e-3)
        require_non_negative("throw deviation_max", self.deviation_max)
        if self.vertical_max is not None:
            require_positive("throw vertical_max", self.vertical_max)
        require_range("throw distance_range", self.distance_range, minimum=1e-3)
        require_range("throw release_height_range", self.release_height_range, minimum=0.0)
        require_range("throw azimuth_range_deg", self.azimuth_range_deg, minimum=-89.0)
        if self.azimuth_range_deg[1] >= 89.0:
            raise ValueError(f"throw azimuth_range_deg must stay within (-89, 89), got {self.azimuth_range_deg}")
        require_shape("throw net_center_in_base", self.net_center_in_base, (3,))
        require_non_negative("throw release_time", self.release_time)
        require_positive("throw reach_margin", self.reach_margin)
        require_range("throw spin_range", self.spin_range, minimum=0.0)
        if self.reach_margin >= 1:
            raise ValueError(f"throw reach_margin must be below 1, got {self.reach_margin}")


@dataclass(frozen=True)
class BallisticThrow:
    """The exact flight of one throw in the world frame (z up)."""

    release_time: float
    release_position: np.ndarray
    release_velocity: np.ndarray
    spin_axis: np.ndarray
    spin_rate: float
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -GRAVITY]))

    def _flight_time(self, t: np.ndarray) -> np.ndarray:
        return np.maximum(np.asarray(t, dtype=float) - self.release_time, 0.0)[..., None]

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """Ball centre (..., 3) at time(s) t."""
        tau = self._flight_time(t)
        return self.release_position + self.release_velocity * tau + 0.5 * self.gravity * tau**2

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Ball velocity (..., 3) at time(s) t (zero while still held)."""
        tau = self._flight_time(t)
        return np.where(tau > 0, self.release_velocity + self.gravity * tau, 0.0)

    def rotation(self, t: float) -> np.ndarray:
        """3x3 world-from-ball rotation (spin starts at the release)."""
        angle = float(self._flight_time(t)[0]) * self.spin_rate
        return Rotation.from_rotvec(self.spin_axis * angle).as_matrix()


def aim_velocity(release_position: np.ndarray, target: np.ndarray, speed: float, gravity: float = GRAVITY) -> np.ndarray:
    """Release velocity of the given speed whose flat (low) arc passes through ``target``."""
    offset = np.asarray(target, dtype=float) - np.asarray(release_position, dtype=float)
    horizontal = np.linalg.norm(offset[:2])
    if horizontal <= 0:
        raise ValueError("aim_velocity needs a target at a horizontal distance from the release point")
    rise = offset[2]
    discriminant = speed**4 - gravity * (gravity * horizontal**2 + 2 * rise * speed**2)
    if discriminant < 0:
        raise ValueError(f"a {speed:.2f} m/s throw cannot reach a target {horizontal:.2f} m away and {rise:+.2f} m up")
    elevation = np.arctan2(speed**2 - np.sqrt(discriminant), gravity * horizontal)
    heading = offset[:2] / horizontal
    return np.array([*(speed * np.cos(elevation) * heading), speed * np.sin(elevation)])


def max_reach(speed: float, rise: float, gravity: float = GRAVITY) -> float:
    """Largest horizontal distance a throw of this speed can reach ending ``rise`` metres higher."""
    squared = (speed**4 - 2 * gravity * rise * speed**2) / gravity**2
    return float(np.sqrt(squared)) if squared > 0 else 0.0


@dataclass(frozen=True)
class AimedThrow:
    """A sampled throw together with what it was aimed at."""

    throw: BallisticThrow
    speed: float
    aim_offset_in_plane: np.ndarray  # (y, z) offset of the aim point from the net centre, m
    distance: float


def _aim_offset(config: ThrowConfig, rng: np.random.Generator) -> np.ndarray:
    """(lateral, vertical) aim offset from the net centre: uniform over the disk, or its band by rejection."""
    while True:
        radius = config.deviation_max * np.sqrt(rng.uniform())
        angle = rng.uniform(0, 2 * np.pi)
        offset = np.array([radius * np.cos(angle), radius * np.sin(angle)])
        if config.vertical_max is None or abs(offset[1]) <= config.vertical_max:
            return offset


def sample_throw(config: ThrowConfig, T_world_base: np.ndarray, rng: np.random.Generator) -> AimedThrow:
    """Draw a throw at the net of a robot whose (nominal) base pose is ``T_world_base``.

    Aim points are uniform over the disk of radius ``deviation_max`` in the base's y-z plane (over
    its band ``|z| <= vertical_max`` when that is set).
    """
    speed = float(rng.uniform(*config.speed_range))
    offset = _aim_offset(config, rng)
    target_base = np.asarray(config.net_center_in_base, dtype=float) + np.array([0.0, offset[0], offset[1]])
    target = T_world_base[:3, :3] @ target_base + T_world_base[:3, 3]
    height = rng.uniform(*config.release_height_range)
    reachable = config.reach_margin * max_reach(speed, target[2] - height)
    distance = min(rng.uniform(*config.distance_range), reachable)
    if distance <= 0.5:
        raise ValueError(f"a {speed:.2f} m/s throw cannot reach the net from more than 0.5 m; raise speed_range")
    azimuth = np.deg2rad(rng.uniform(*config.azimuth_range_deg))
    forward = T_world_base[:3, 0].copy()
    forward[2] = 0.0
    forward /= np.linalg.norm(forward)
    lateral = np.array([-forward[1], forward[0], 0.0])
    release = target + distance * (np.cos(azimuth) * forward + np.sin(azimuth) * lateral)
    release[2] = height
    spin_axis = rng.standard_normal(3)
    throw = BallisticThrow(
        release_time=config.release_time,
        release_position=release,
        release_velocity=aim_velocity(release, target, speed),
        spin_axis=spin_axis / np.linalg.norm(spin_axis),
        spin_rate=float(rng.uniform(*config.spin_range)),
    )
    return AimedThrow(throw, speed, offset, float(distance))
