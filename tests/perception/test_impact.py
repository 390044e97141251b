"""Impact point on the plane through the base origin spanned by gravity and base y."""

import cv2
import numpy as np
import pytest

from legged_catch.perception.impact import MedianImpactFilter, impact_point, impact_sigma_m
from legged_catch.perception.throw import ThrowConfig, ThrowTrack
from legged_catch.perception.trajectory import Trajectory

G = np.array([0.0, 0.0, -9.81])


def _pose(rotation_vector, translation):
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.asarray(rotation_vector, dtype=float))[0]
    T[:3, 3] = translation
    return T


def test_level_base_matches_closed_form():
    # Base at (1, 0.5, 0.6), level: the plane is x = 1; the ball crosses it at t = (4 - 1) / 10.
    trajectory = Trajectory(np.array([4.0, 0.2, 1.0]), np.array([-10.0, 0.5, 2.0]), 0)
    point, t_imp = impact_point(trajectory, _pose([0, 0, 0], [1.0, 0.5, 0.6]))
    assert t_imp == pytest.approx(0.3)
    expected = np.array([4.0, 0.2, 1.0]) + np.array([-10.0, 0.5, 2.0]) * 0.3 + 0.5 * G * 0.09 - [1.0, 0.5, 0.6]
    np.testing.assert_allclose(point, expected, atol=1e-12)
    assert point[0] == pytest.approx(0.0, abs=1e-12)


def test_yawed_and_tilted_base_uses_gravity_aligned_plane():
    T_wb = _pose([0.05, -0.1, 0.7], [0.3, -0.2, 0.55])
    trajectory = Trajectory(np.array([3.0, 2.0, 1.1]), np.array([-6.0, -4.0, 3.0]), 0)
    point, t_imp = impact_point(trajectory, T_wb)
    g_base = T_wb[:3, :3].T @ G
    normal = np.cross([0.0, 1.0, 0.0], g_base)
    # On the plane, and it is the parabola's point at t_imp (in the base frame).
    assert normal @ point == pytest.approx(0.0, abs=1e-9)
    world = trajectory.position(t_imp * 1e6)
    np.testing.assert_allclose(T_wb[:3, :3] @ point + T_wb[:3, 3], world, atol=1e-9)
    # The plane contains gravity, so the crossing time solves a linear equation: unique.
    times = np.linspace(-1, 2, 30001)
    signed = (trajectory.position(times * 1e6) - T_wb[:3, 3]) @ (T_wb[:3, :3] @ normal)
    assert abs(times[np.argmin(np.abs(signed))] - t_imp) < 1e-3


def test_motion_parallel_to_plane_has_no_impact():
    trajectory = Trajectory(np.array([2.0, 0.0, 1.0]), np.array([0.0, 3.0, 1.0]), 0)
    assert impact_point(trajectory, np.eye(4)) is None


def test_median_filter_rejects_outlier_estimates_and_resets():
    median = MedianImpactFilter(window=5)
    for estimate in ([0.0, 0.1, 0.5], [0.0, 0.12, 0.52], [0.0, 3.0, -2.0], [0.0, 0.11, 0.49]):
        value = median.push(np.array(estimate))
    np.testing.assert_allclose(value, [0.0, 0.115, 0.495])
    median.reset()
    assert median.value() is None
    with pytest.raises(ValueError):
        MedianImpactFilter(window=0)


def test_throw_track_starts_a_new_throw_after_missed_updates():
    track = ThrowTrack(ThrowConfig(reset_after_missed=3, min_points_for_fit=2))
    pose = np.eye(4)
    assert track.record(0, np.zeros(3), pose) is True
    assert track.record(5_000, np.ones(3), pose) is False
    assert track.ready and len(track) == 2
    for t in (10_000, 15_000):
        track.record(t, None, pose)
    assert track.record(20_000, np.ones(3), pose) is False  # two misses: same throw
    for t in (25_000, 30_000, 35_000):
        track.record(t, None, pose)
    assert track.record(40_000, np.full(3, 2.0), pose) is True  # three misses: new throw
    detections = track.arrays()
    assert detections.t_us.tolist() == [40_000] and detections.points.tolist() == [[2.0, 2.0, 2.0]]
    assert detections.rotations.shape == (1, 3, 3) and detections.camera_positions.tolist() == [[0.0, 0.0, 0.0]]


def test_impact_sigma_follows_the_velocity_covariance():
    # Straight at the level base's plane x = 0 at 10 m/s from 2 m: the crossing is 0.2 s away,
    # so a sideways velocity error of 1 m/s moves the impact 0.2 m sideways.
    trajectory = Trajectory(np.array([2.0, 0.0, 1.0]), np.array([-10.0, 0.0, 0.0]), 0)
    covariance = np.zeros((6, 6))
    covariance[4, 4] = 1.0
    assert impact_sigma_m(trajectory, covariance, np.eye(4)) == pytest.approx(0.2, rel=1e-4)
    assert impact_sigma_m(Trajectory(np.zeros(3), np.array([0.0, 1.0, 0.0]), 0), covariance, np.eye(4)) is None


def test_impact_sigma_matches_finite_differences_on_a_turned_base():
    # The closed-form Jacobian against central differences of impact_point, with a tilted,
    # yawed base (gravity not along base z) and a full covariance.
    trajectory = Trajectory(np.array([3.0, 0.4, 1.2]), np.array([-8.0, 0.7, 3.0]), 0)
    base = _pose([0.05, -0.1, 0.6], [0.3, -0.2, 0.5])
    root = np.random.default_rng(3).normal(size=(6, 6)) * 0.05
    covariance = root @ root.T
    columns = []
    for k in range(6):
        offset = np.zeros(6)
        offset[k] = 1e-5
        ends = [impact_point(Trajectory(trajectory.p0 + s * offset[:3], trajectory.v0 + s * offset[3:], 0), base)[0] for s in (1.0, -1.0)]
        columns.append((ends[0] - ends[1]) / 2e-5)
    jacobian = np.column_stack(columns)
    expected = np.sqrt(np.trace(jacobian @ covariance @ jacobian.T))
    assert impact_sigma_m(trajectory, covariance, base) == pytest.approx(expected, rel=1e-6)
