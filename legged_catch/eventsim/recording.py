"""One simulated throw on disk: events, IMU, poses and ground truth in a single ``.npz`` file.

Format version 1 (all arrays; times are int64 microseconds since the start of the recording):

| key | shape, dtype | meaning |
|---|---|---|
| events_x, events_y | (E,) uint16 | pixel column / row |
| events_t_us | (E,) int64 | timestamp, sorted |
| events_p | (E,) int8 | polarity, +1 brighter, -1 darker |
| imu_t_us | (I,) int64 | IMU sample times (800 Hz) |
| imu_gyro_rad_s, imu_acc_m_s2 | (I, 3) float64 | camera-frame gyro / specific force, noise and bias included |
| imu_gyro_bias, imu_acc_bias | (3,) float64 | the constant biases in those samples |
| pose_t_us | (P,) int64 | pose sample times |
| T_world_camera, T_world_base | (P, 4, 4) float64 | camera (OpenCV axes) and base poses, world z up |
| ball_position_world | (P, 3) float64 | ball centre |
| impact_point_base | (P, 3) float64 | true impact on each pose's catching plane, in that base frame |
| impact_time_us | (P,) int64 | when the ball crosses each pose's catching plane |
| release_t_us, crossing_t_us | () int64 | release; crossing of the moving base's catching plane |
| release_position, release_velocity, gravity | (3,) float64 | exact ballistic flight parameters |
| crossing_point_base | (3,) float64 | where the ball crosses the catching plane, in the base frame of that instant |
| camera_size | (2,) int64 | width, height |
| camera_intrinsics | (4,) float64 | fx, fy, cx, cy |
| camera_distortion | (5,) float64 | k1, k2, p1, p2, k3 (plumb bob) |
| T_base_camera | (4, 4) float64 | camera mount |
| ball_diameter, speed, aim_deviation | () float64 | m, m/s (release), m (aim point to net centre) |
| net_center_base | (3,) float64 | net centre in the base frame |
| seed, format_version | () int64 | |
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from legged_catch.eventsim.event_model import Events

FORMAT_VERSION = 1

_SCHEMA: dict[str, tuple[tuple, type]] = {
    "events_x": (("E",), np.uint16),
    "events_y": (("E",), np.uint16),
    "events_t_us": (("E",), np.int64),
    "events_p": (("E",), np.int8),
    "imu_t_us": (("I",), np.int64),
    "imu_gyro_rad_s": (("I", 3), np.float64),
    "imu_acc_m_s2": (("I", 3), np.float64),
    "imu_gyro_bias": ((3,), np.float64),
    "imu_acc_bias": ((3,), np.float64),
    "pose_t_us": (("P",), np.int64),
    "T_world_camera": (("P", 4, 4), np.float64),
    "T_world_base": (("P", 4, 4), np.float64),
    "ball_position_world": (("P", 3), np.float64),
    "impact_point_base": (("P", 3), np.float64),
    "impact_time_us": (("P",), np.int64),
    "release_t_us": ((), np.int64),
    "crossing_t_us": ((), np.int64),
    "release_position": ((3,), np.float64),
    "release_velocity": ((3,), np.float64),
    "gravity": ((3,), np.float64),
    "crossing_point_base": ((3,), np.float64),
    "camera_size": ((2,), np.int64),
    "camera_intrinsics": ((4,), np.float64),
    "camera_distortion": ((5,), np.float64),
    "T_base_camera": ((4, 4), np.float64),
    "ball_diameter": ((), np.float64),
    "speed": ((), np.float64),
    "aim_deviation": ((), np.float64),
    "net_center_base": ((3,), np.float64),
    "seed": ((), np.int64),
    "format_version": ((), np.int64),
}


@dataclass
class Recording:
    """All arrays of one throw, named as in the file (see the module docstring)."""

    events_x: np.ndarray
    events_y: np.ndarray
    events_t_us: np.ndarray
    events_p: np.ndarray
    imu_t_us: np.ndarray
    imu_gyro_rad_s: np.ndarray
    imu_acc_m_s2: np.ndarray
    imu_gyro_bias: np.ndarray
    imu_acc_bias: np.ndarray
    pose_t_us: np.ndarray
    T_world_camera: np.ndarray
    T_world_base: np.ndarray
    ball_position_world: np.ndarray
    impact_point_base: np.ndarray
    impact_time_us: np.ndarray
    release_t_us: np.ndarray
    crossing_t_us: np.ndarray
    release_position: np.ndarray
    release_velocity: np.ndarray
    gravity: np.ndarray
    crossing_point_base: np.ndarray
    camera_size: np.ndarray
    camera_intrinsics: np.ndarray
    camera_distortion: np.ndarray
    T_base_camera: np.ndarray
    ball_diameter: np.ndarray
    speed: np.ndarray
    aim_deviation: np.ndarray
    net_center_base: np.ndarray
    seed: np.ndarray
    format_version: np.ndarray

    def __post_init__(self) -> None:
        for item in fields(self):
            setattr(self, item.name, np.asarray(getattr(self, item.name), dtype=_SCHEMA[item.name][1]))
        validate(vars(self))

    @property
    def events(self) -> Events:
        return Events(self.events_x, self.events_y, self.events_t_us, self.events_p)

    @property
    def duration_s(self) -> float:
        return float(self.pose_t_us[-1]) * 1e-6 if self.pose_t_us.size else 0.0

    @property
    def crossing_deviation(self) -> float:
        """Distance (m) of the true crossing point from the net centre."""
        return float(np.linalg.norm(self.crossing_point_base - self.net_center_base))

    def save(self, path: str | Path) -> Path:
        """Write the recording as a compressed npz (parent folders are created)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, **{item.name: getattr(self, item.name) for item in fields(self)})
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Recording":
        """Read and check a recording written by ``save``."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no recording at {path}")
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        missing = sorted(set(_SCHEMA) - set(arrays))
        if missing:
            raise ValueError(f"{path} is not an eventsim recording: missing {missing}")
        version = int(arrays["format_version"])
        if version != FORMAT_VERSION:
            raise ValueError(f"{path} has format version {version}; this reader knows {FORMAT_VERSION}")
        return cls(**{key: arrays[key] for key in _SCHEMA})


def validate(arrays: dict[str, np.ndarray]) -> None:
    """Check shapes (with consistent E, I, P lengths), finiteness, polarity and time order."""
    sizes: dict[str, int] = {}
    for key, (shape, _) in _SCHEMA.items():
        array = arrays[key]
        if array.ndim != len(shape):
            raise ValueError(f"recording field {key} must have {len(shape)} dimensions, got shape {array.shape}")
        for axis, (expected, actual) in enumerate(zip(shape, array.shape)):
            if isinstance(expected, str):
                if sizes.setdefault(expected, actual) != actual:
                    raise ValueError(f"recording field {key} has {actual} rows on axis {axis}; other {expected}-sized fields have {sizes[expected]}")
            elif expected != actual:
                raise ValueError(f"recording field {key} must have shape {shape}, got {array.shape}")
        if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
            raise ValueError(f"recording field {key} contains NaN or infinite values")
    if arrays["events_p"].size and not np.all(np.abs(arrays["events_p"]) == 1):
        raise ValueError("recording events_p must hold only -1 and +1")
    for key in ("events_t_us", "imu_t_us", "pose_t_us"):
        if np.any(np.diff(arrays[key]) < 0):
            raise ValueError(f"recording {key} must be sorted in time")
    width, height = arrays["camera_size"]
    if arrays["events_x"].size and (arrays["events_x"].max() >= width or arrays["events_y"].max() >= height):
        raise ValueError(f"recording events lie outside the {width}x{height} sensor")
