"""The event camera's IMU (DVXplorer: BMI160 at 800 Hz), expressed in the camera frame.

Rates and specific force come from the camera trajectory by central differences (step 0.1 ms,
error far below the sensor noise); each throw draws a constant bias plus white noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.validation import require_non_negative, require_positive

PoseFunction = Callable[[np.ndarray], np.ndarray]  # times (N,) -> T_world_camera (N, 4, 4)
_DIFFERENCE_STEP = 1e-4  # s


@dataclass(frozen=True)
class ImuConfig:
    """Rate and noise of the IMU; noise densities of the order of the BMI160 data sheet's."""

    rate_hz: float = 800.0
    gyro_noise_density: float = 1.4e-4  # rad/s/sqrt(Hz)
    acc_noise_density: float = 1.8e-3  # m/s^2/sqrt(Hz)
    gyro_bias_std: float = 5e-3  # rad/s, drawn once per recording
    acc_bias_std: float = 0.05  # m/s^2, drawn once per recording

    def __post_init__(self) -> None:
        require_positive("imu rate_hz", self.rate_hz)
        for name in ("gyro_noise_density", "acc_noise_density", "gyro_bias_std", "acc_bias_std"):
            require_non_negative(f"imu {name}", getattr(self, name))


@dataclass
class ImuSamples:
    """Measured IMU samples plus the biases drawn for them (ground truth)."""

    t: np.ndarray  # (N,) s
    gyro: np.ndarray  # (N, 3) rad/s, camera frame
    acc: np.ndarray  # (N, 3) m/s^2 specific force, camera frame
    gyro_bias: np.ndarray  # (3,)
    acc_bias: np.ndarray  # (3,)


def true_angular_velocity(pose: PoseFunction, times: np.ndarray) -> np.ndarray:
    """Body-frame angular velocity (N, 3) of the pose trajectory."""
    before, after = pose(times - _DIFFERENCE_STEP), pose(times + _DIFFERENCE_STEP)
    relative = np.einsum("nji,njk->nik", before[:, :3, :3], after[:, :3, :3])
    return Rotation.from_matrix(relative).as_rotvec() / (2 * _DIFFERENCE_STEP)


def true_specific_force(pose: PoseFunction, times: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """Body-frame specific force (N, 3) = R^T (a - g): what an ideal accelerometer reads."""
    before, now, after = (pose(times + step)[:, :3, 3] for step in (-_DIFFERENCE_STEP, 0.0, _DIFFERENCE_STEP))
    acceleration = (after - 2 * now + before) / _DIFFERENCE_STEP**2
    rotations = pose(times)[:, :3, :3]
    return np.einsum("nji,nj->ni", rotations, acceleration - gravity)


def simulate_imu(pose: PoseFunction, duration: float, config: ImuConfig, gravity: np.ndarray, rng: np.random.Generator) -> ImuSamples:
    """IMU samples over [0, duration] for the camera trajectory ``pose``."""
    times = np.arange(0.0, duration, 1.0 / config.rate_hz)
    sigma_gyro = config.gyro_noise_density * np.sqrt(config.rate_hz)
    sigma_acc = config.acc_noise_density * np.sqrt(config.rate_hz)
    gyro_bias = rng.normal(0.0, config.gyro_bias_std, 3)
    acc_bias = rng.normal(0.0, config.acc_bias_std, 3)
    gyro = true_angular_velocity(pose, times) + gyro_bias + rng.normal(0.0, sigma_gyro, (times.size, 3))
    acc = true_specific_force(pose, times, gravity) + acc_bias + rng.normal(0.0, sigma_acc, (times.size, 3))
    return ImuSamples(times, gyro, acc, gyro_bias, acc_bias)
