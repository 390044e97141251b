"""Malformed events, IMU samples and poses raise clear errors."""

import numpy as np
import pytest

from legged_catch.perception import CameraModel, EventInputError, Frontend, FrontendConfig
from legged_catch.perception.events import make_event_packet

CAMERA = CameraModel(64, 48, 50.0, 50.0, 32.0, 24.0)


def _events(n=5):
    return np.arange(n) % 64, np.arange(n) % 48, np.arange(n) * 10, np.arange(n) % 2


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(x=np.array([0, 1, 64, 2, 3])), "x outside the sensor"),
        (dict(y=np.array([0, -1, 2, 3, 4])), "y outside the sensor"),
        (dict(t_us=np.array([0, 10, 5, 20, 30])), "timestamps go backwards at index 2"),
        (dict(p=np.array([0, 1, 2, 1, 0])), "polarity"),
        (dict(p=np.array([-1, 0, 1, 1, 0])), "polarity"),
        (dict(x=np.array([0.0, 1.5, 2.0, 3.0, 4.0])), "whole numbers"),
        (dict(t_us=np.array([0.0, np.nan, 2.0, 3.0, 4.0])), "NaN"),
        (dict(x=np.array(["a", "b", "c", "d", "e"])), "dtype"),
        (dict(y=np.zeros((5, 1), dtype=int)), "1-D"),
        (dict(p=np.array([0, 1, 1])), "same length"),
    ],
)
def test_bad_events_raise(change, message):
    x, y, t, p = _events()
    arrays = dict(x=x, y=y, t_us=t, p=p) | change
    with pytest.raises(EventInputError, match=message):
        make_event_packet(arrays["x"], arrays["y"], arrays["t_us"], arrays["p"], 64, 48)


@pytest.mark.parametrize("polarity", [np.int8, np.bool_])
def test_sensor_dtypes_give_the_numpy_checks_packet_and_errors(polarity):
    """int16 pixels, int64 times and int8 / bool polarity take the compiled checks: the same
    packet as numpy's checks, and bad input still raises their messages."""
    from legged_catch.perception.events import _checked_packet, _packet_of_sensor_arrays

    rng = np.random.default_rng(0)
    x, y = rng.integers(0, 64, 1000).astype(np.int16), rng.integers(0, 48, 1000).astype(np.int16)
    t, p = np.sort(rng.integers(0, 10_000, 1000)), rng.integers(0, 2, 1000).astype(polarity)
    compiled, checked = _packet_of_sensor_arrays(x, y, t, p, 64, 48), _checked_packet(x, y, t, p, 64, 48)
    for name in ("x", "y", "t_us", "p"):
        assert getattr(compiled, name).dtype == getattr(checked, name).dtype
        np.testing.assert_array_equal(getattr(compiled, name), getattr(checked, name))
    bad = [(dict(x=np.int16(64)), "x outside the sensor"), (dict(y=np.int16(-1)), "y outside the sensor"), (dict(t=-1), "go backwards at index 500")]
    if polarity is np.int8:
        bad += [(dict(p=np.int8(2)), "polarity"), (dict(p=np.int8(-1)), "polarity")]  # 2; a -1 among zeros
    for change, message in bad:
        arrays = dict(x=x.copy(), y=y.copy(), t=t.copy(), p=p.copy())
        for name, value in change.items():
            arrays[name][500] = value
        with pytest.raises(EventInputError, match=message):
            make_event_packet(arrays["x"], arrays["y"], arrays["t"], arrays["p"], 64, 48)


def test_polarity_conventions_agree():
    x, y, t, _ = _events(4)
    binary = make_event_packet(x, y, t, np.array([0, 1, 1, 0]), 64, 48)
    signed = make_event_packet(x, y, t, np.array([-1, 1, 1, -1]), 64, 48)
    boolean = make_event_packet(x, y, t, np.array([False, True, True, False]), 64, 48)
    floats = make_event_packet(x, y, t, np.array([-1.0, 1.0, 1.0, -1.0]), 64, 48)
    packets = (binary, signed, boolean, floats)
    assert all(packet.p.tolist() == [-1, 1, 1, -1] and packet.p.dtype == np.int8 for packet in packets)


def test_frontend_rejects_stream_going_backwards_between_pushes():
    frontend = Frontend(FrontendConfig(camera=CAMERA))
    x, y, t, p = _events()
    frontend.push_events(x, y, t + 100, p)
    with pytest.raises(EventInputError, match="between pushes"):
        frontend.push_events(x, y, t, p)


def test_frontend_rejects_bad_imu_and_poses():
    frontend = Frontend(FrontendConfig(camera=CAMERA))
    with pytest.raises(EventInputError, match=r"gyro_rad_s must have shape \(2, 3\)"):
        frontend.push_imu([0, 1], np.zeros((2, 2)), np.zeros((2, 3)))
    with pytest.raises(EventInputError, match="NaN"):
        frontend.push_imu([0], [np.nan, 0, 0], [0, 0, 9.81])
    frontend.push_imu([10], [0, 0, 0], [0, 0, 9.81])
    with pytest.raises(EventInputError, match="IMU timestamps go backwards"):
        frontend.push_imu([5], [0, 0, 0], [0, 0, 9.81])
    with pytest.raises(EventInputError, match="4x4"):
        frontend.push_pose(0, np.eye(3), np.eye(4))
    skewed = np.eye(4)
    skewed[0, 1] = 0.5
    with pytest.raises(EventInputError, match="rotation"):
        frontend.push_pose(0, np.eye(4), skewed)
    frontend.push_pose(100, np.eye(4), np.eye(4))
    with pytest.raises(EventInputError, match="pose timestamps go backwards"):
        frontend.push_pose(50, np.eye(4), np.eye(4))


def test_update_needs_a_pose_and_monotonic_time():
    frontend = Frontend(FrontendConfig(camera=CAMERA))
    with pytest.raises(EventInputError, match="push_pose"):
        frontend.update(1000)
    frontend.push_pose(0, np.eye(4), np.eye(4))
    estimate = frontend.update(1000)
    assert estimate.impact_point_base is None and estimate.trajectory is None and estimate.detections.shape == (0, 3)
    with pytest.raises(EventInputError, match="update times go backwards"):
        frontend.update(500)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(fx=-1.0), "focal"),
        (dict(dist=(0.1, 0.2)), "dist"),
        (dict(width=0), "size"),
    ],
)
def test_bad_camera_raises(kwargs, message):
    params = dict(width=64, height=48, fx=50.0, fy=50.0, cx=32.0, cy=24.0) | kwargs
    with pytest.raises(ValueError, match=message):
        CameraModel(**params)


def test_bad_config_raises():
    with pytest.raises(ValueError, match="ball_diameter"):
        FrontendConfig(camera=CAMERA, ball_diameter=0.0)
    with pytest.raises(TypeError, match="CameraModel"):
        FrontendConfig(camera=(640, 480))
