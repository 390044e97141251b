"""Scripted motion of the robot's base while it waits for the ball: sway of the body and bob.

Anything with a ``T_world_base(times) -> (N, 4, 4)`` method can drive the simulator; this module
gives the default, a sum of sinusoids, and ``LoggedEgoMotion`` for poses logged from the MuJoCo sim.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from legged_catch.eventsim.validation import require_non_negative, require_positive


class EgoMotion(Protocol):
    """Source of base poses in the world at arbitrary times."""

    def T_world_base(self, times: np.ndarray) -> np.ndarray:
        """(N, 4, 4) base poses at the times (N,) in seconds."""


@dataclass(frozen=True)
class OscillationConfig:
    """Amplitude and frequency of one sinusoidal degree of freedom."""

    amplitude: float
    frequency_hz: float

    def __post_init__(self) -> None:
        require_non_negative("oscillation amplitude", self.amplitude)
        require_positive("oscillation frequency_hz", self.frequency_hz)


@dataclass(frozen=True)
class ScriptedEgoMotionConfig:
    """A standing quadruped under its balance controller: about a degree of rotation (peak
    rate about 0.2 rad/s) and a centimetre of bob and sway. Assumed values (the paper gives
    none); ``scaled`` makes harder variants."""

    base_height: float = 0.55  # m; the sole is about 0.55 m below the base (REFERENCE 3)
    yaw_deg: OscillationConfig = OscillationConfig(1.5, 0.6)
    pitch_deg: OscillationConfig = OscillationConfig(1.0, 1.5)
    roll_deg: OscillationConfig = OscillationConfig(1.0, 1.1)
    bob_m: OscillationConfig = OscillationConfig(0.008, 2.0)
    sway_m: OscillationConfig = OscillationConfig(0.005, 0.9)

    def __post_init__(self) -> None:
        require_positive("ego-motion base_height", self.base_height)

    def scaled(self, factor: float) -> "ScriptedEgoMotionConfig":
        """The same motion with every amplitude multiplied by ``factor`` (0: a still robot)."""
        require_non_negative("ego-motion scale factor", factor)
        names = ("yaw_deg", "pitch_deg", "roll_deg", "bob_m", "sway_m")
        return replace(self, **{name: replace(getattr(self, name), amplitude=getattr(self, name).amplitude * factor) for name in names})


class ScriptedEgoMotion:
    """Sum-of-sinusoids base motion with phases drawn from the seed."""

    def __init__(self, config: ScriptedEgoMotionConfig, rng: np.random.Generator):
        self.config = config
        self._phases = rng.uniform(0, 2 * np.pi, 5)

    def _wave(self, oscillation: OscillationConfig, phase: float, times: np.ndarray) -> np.ndarray:
        return oscillation.amplitude * np.sin(2 * np.pi * oscillation.frequency_hz * times + phase)

    def T_world_base(self, times: np.ndarray) -> np.ndarray:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        c = self.config
        yaw, pitch, roll, bob, sway = (
            self._wave(oscillation, phase, times)
            for oscillation, phase in zip((c.yaw_deg, c.pitch_deg, c.roll_deg, c.bob_m, c.sway_m), self._phases)
        )
        poses = np.tile(np.eye(4), (times.size, 1, 1))
        poses[:, :3, :3] = Rotation.from_euler("ZYX", np.stack([yaw, pitch, roll], axis=1), degrees=True).as_matrix()
        poses[:, 1, 3] = sway
        poses[:, 2, 3] = c.base_height + bob
        return poses

    def nominal_T_world_base(self) -> np.ndarray:
        """The pose the motion oscillates about (used to aim throws)."""
        pose = np.eye(4)
        pose[2, 3] = self.config.base_height
        return pose


class LoggedEgoMotion:
    """Base poses logged at increasing times (e.g. each physics step of the MuJoCo robot), interpolated:
    positions linearly, rotations by slerp; before the first or after the last sample the pose holds."""

    def __init__(self, times: np.ndarray, T_world_base: np.ndarray):
        times = np.asarray(times, dtype=float)
        poses = np.asarray(T_world_base, dtype=float)
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"logged ego motion needs at least 2 sample times (N,), got shape {times.shape}")
        if poses.shape != (times.size, 4, 4):
            raise ValueError(f"logged poses must have shape ({times.size}, 4, 4), got {poses.shape}")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(poses))):
            raise ValueError("logged ego motion holds NaN or inf")
        if np.any(np.diff(times) <= 0):
            raise ValueError("logged ego motion times must increase")
        self._times, self._positions = times, poses[:, :3, 3]
        self._slerp = Slerp(times, Rotation.from_matrix(poses[:, :3, :3]))

    def T_world_base(self, times: np.ndarray) -> np.ndarray:
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), self._times[0], self._times[-1])
        poses = np.tile(np.eye(4), (times.size, 1, 1))
        poses[:, :3, :3] = self._slerp(times).as_matrix()
        poses[:, :3, 3] = np.stack([np.interp(times, self._times, axis) for axis in self._positions.T], axis=1)
        return poses
