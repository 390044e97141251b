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


def _numpy_append(state, t_new, gyro_new, history_us):
    """The IMU buffer's append as numpy array operations (the compiled one must match it)."""
    t, gyro, angle = state
    previous = angle[-1] if t.size else np.zeros(3)
    tt = np.concatenate([t[-1:], t_new])
    gg = np.concatenate([gyro[-1:], gyro_new])
    steps = 0.5 * (gg[1:] + gg[:-1]) * (np.diff(tt) * 1e-6)[:, None]
    new_angle = np.vstack([previous, previous + np.cumsum(steps, axis=0)])[1 if t.size else 0 :]
    t, gyro, angle = np.concatenate([t, t_new]), np.concatenate([gyro, gyro_new]), np.concatenate([angle, new_angle])
    keep = t > t[-1] - history_us
    keep[-1] = True
    return t[keep], gyro[keep], angle[keep]


def test_append_is_the_numpy_integral_bit_for_bit():
    """Packets of one to many samples, repeated times, negative zeros and the history's trimming."""
    rng = np.random.default_rng(9)
    imu = ImuBuffer(history_us=20_000)
    state = (np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3)))
    now = 1000
    for _ in range(300):
        n = int(rng.choice([1, 1, 2, 5, 17]))
        t_new = now + np.cumsum(rng.choice([0, 700, 1000, 5000], n)).astype(np.int64)
        gyro_new = rng.normal(0.0, 0.6, (n, 3)) * rng.choice([1.0, 0.0, -0.0], (n, 3))
        now = int(t_new[-1])
        imu.append(make_imu_packet(t_new, gyro_new, np.zeros((n, 3)), imu.last_t_us))
        state = _numpy_append(state, t_new, gyro_new, 20_000)
        for got, want in zip((imu._t, imu._gyro, imu._angle), state):
            assert got.tobytes() == want.tobytes()  # signed zeros too
        assert imu._t_float.tobytes() == state[0].astype(np.float64).tobytes() and imu.last_t_us == now
