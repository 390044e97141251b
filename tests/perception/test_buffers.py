"""The IMU buffer's rotations: the turn to a time is the difference of the angles, bit for bit."""

import numpy as np

from legged_catch.perception.buffers import ImuBuffer
from legged_catch.perception.events import make_imu_packet


def test_turn_to_is_the_difference_of_the_angles_bit_for_bit():
    rng = np.random.default_rng(8)
    imu = ImuBuffer(history_us=200_000)
    t_samples = np.cumsum(rng.integers(800, 1200, 60)).astype(np.int64)
    imu.append(make_imu_packet(t_samples, rng.normal(0.0, 0.5, (60, 3)), np.zeros((60, 3)), None))
    times = np.concatenate([t_samples[:5], rng.integers(t_samples[0] - 3000, t_samples[-1] + 3000, 200)]).astype(np.int64)
    for t_end in (int(t_samples[30]), int(t_samples[-1]) + 1500, int(t_samples[0]) - 700):
        angles = imu.angle_at(np.append(times, t_end))
        np.testing.assert_array_equal(imu.turn_to(times, t_end), angles[:-1] - angles[-1])


def test_turn_to_without_samples_is_zero():
    assert np.array_equal(ImuBuffer(history_us=1000).turn_to(np.arange(4), 10), np.zeros((4, 3)))
