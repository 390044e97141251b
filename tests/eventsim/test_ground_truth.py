"""The ballistic ground truth is exact: flight, aiming and the impact on the catching plane."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from legged_catch.eventsim.ground_truth import catching_plane_normals, impact_on_plane, impact_point_in_base
from legged_catch.eventsim.throw import GRAVITY, BallisticThrow, ThrowConfig, aim_velocity, max_reach, sample_throw


def _throw(release_velocity=(-10.0, 0.5, 2.0)) -> BallisticThrow:
    return BallisticThrow(0.1, np.array([4.0, 0.3, 1.5]), np.array(release_velocity), np.array([0.0, 0.0, 1.0]), 5.0)


def test_flight_follows_the_parabola_and_is_held_before_release():
    throw = _throw()
    times = np.array([0.0, 0.1, 0.35, 0.6])
    tau = np.maximum(times - 0.1, 0)[:, None]
    expected = throw.release_position + throw.release_velocity * tau + 0.5 * np.array([0, 0, -GRAVITY]) * tau**2
    np.testing.assert_allclose(throw.position(times), expected, atol=1e-12)
    np.testing.assert_allclose(throw.velocity(0.0), 0.0)
    np.testing.assert_allclose(throw.velocity(0.6), throw.release_velocity + np.array([0, 0, -GRAVITY]) * 0.5, atol=1e-12)


@pytest.mark.parametrize("speed", [6.5, 9.0, 15.0])
def test_aimed_throw_passes_exactly_through_its_target(speed):
    release, target = np.array([4.0, 0.4, 1.6]), np.array([0.0, -0.2, 1.05])
    velocity = aim_velocity(release, target, speed)
    assert np.linalg.norm(velocity) == pytest.approx(speed, rel=1e-12)
    flight = np.linalg.norm((target - release)[:2]) / np.linalg.norm(velocity[:2])
    throw = BallisticThrow(0.0, release, velocity, np.array([1.0, 0, 0]), 0.0)
    np.testing.assert_allclose(throw.position(flight), target, atol=1e-9)


def test_aiming_beyond_reach_names_the_problem():
    with pytest.raises(ValueError, match="cannot reach"):
        aim_velocity(np.array([4.0, 0, 1.0]), np.zeros(3) + [0, 0, 1.0], 5.0)
    assert max_reach(5.0, 0.0) == pytest.approx(25.0 / GRAVITY)


def test_impact_on_a_static_base_is_the_aim_point():
    base = np.eye(4)
    base[2, 3] = 0.55
    aimed = sample_throw(ThrowConfig(), base, np.random.default_rng(4))
    point = impact_point_in_base(aimed.throw, base)[0]
    expected = np.array([0.0, *aimed.aim_offset_in_plane]) + ThrowConfig().net_center_in_base
    np.testing.assert_allclose(point, expected, atol=1e-9)


def test_impact_time_is_the_root_of_the_plane_equation_for_a_turned_base():
    throw = _throw()
    base = np.eye(4)
    angle = np.deg2rad(12.0)
    base[:3, :3] = [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    base[:3, 3] = [0.1, -0.05, 0.55]
    normal = catching_plane_normals(base[None], throw.gravity)[0]
    root = brentq(lambda t: normal @ (throw.position(t) - base[:3, 3]), 0.1, 2.0, xtol=1e-14)
    times, points = impact_on_plane(throw, base)
    assert times[0] == pytest.approx(root, abs=1e-10)
    np.testing.assert_allclose(points[0], throw.position(root), atol=1e-9)
    assert abs(impact_point_in_base(throw, base)[0][0]) < 1e-9  # on the plane: base x = 0


def test_ball_flying_parallel_to_the_plane_has_no_impact():
    times, _ = impact_on_plane(_throw(release_velocity=(0.0, 3.0, 1.0)), np.eye(4))
    assert np.isnan(times[0])


def test_recorded_truth_matches_the_stored_flight(small_recording):
    r = small_recording
    tau = np.maximum(r.pose_t_us * 1e-6 - r.release_t_us * 1e-6, 0)[:, None]
    expected = r.release_position + r.release_velocity * tau + 0.5 * r.gravity * tau**2
    np.testing.assert_allclose(r.ball_position_world, expected, atol=1e-9)
    throw = BallisticThrow(float(r.release_t_us) * 1e-6, r.release_position, r.release_velocity, np.array([1.0, 0, 0]), 0.0)
    np.testing.assert_allclose(r.impact_point_base, impact_point_in_base(throw, r.T_world_base), atol=1e-9)
    # The crossing of the moving plane agrees with the fixed plane of the pose nearest in time.
    nearest = np.argmin(np.abs(r.pose_t_us - r.crossing_t_us))
    assert abs(r.impact_time_us[nearest] - r.crossing_t_us) < 100
    np.testing.assert_allclose(r.impact_point_base[nearest], r.crossing_point_base, atol=5e-3)
    assert np.linalg.norm(r.crossing_point_base - r.net_center_base) < ThrowConfig().deviation_max + 0.05


class StandingStill:
    """A base that never moves (any object with T_world_base can drive the simulator)."""

    def T_world_base(self, times):
        poses = np.tile(np.eye(4), (len(np.atleast_1d(times)), 1, 1))
        poses[:, 2, 3] = 0.55
        return poses


def test_simulated_crossing_of_a_still_robot_is_the_aim_point(small_config):
    from legged_catch.eventsim.simulator import simulate_throw

    still = StandingStill()
    aimed = sample_throw(small_config.throw, still.T_world_base(0.0)[0], np.random.default_rng(8))
    recording, _ = simulate_throw(small_config, seed=0, aimed=aimed, ego=still)
    expected = np.array([0.0, *aimed.aim_offset_in_plane]) + small_config.throw.net_center_in_base
    np.testing.assert_allclose(recording.crossing_point_base, expected, atol=1e-9)
    np.testing.assert_allclose(recording.impact_point_base, np.broadcast_to(expected, recording.impact_point_base.shape), atol=1e-9)
    assert np.allclose(recording.imu_gyro_rad_s.mean(axis=0), recording.imu_gyro_bias, atol=1e-3)


def test_aim_band_keeps_the_disk_and_limits_the_height():
    base = np.eye(4)
    band = ThrowConfig(vertical_max=0.15)
    offsets = np.array([sample_throw(band, base, np.random.default_rng(s)).aim_offset_in_plane for s in range(200)])
    assert np.all(np.abs(offsets[:, 1]) <= 0.15) and np.all(np.linalg.norm(offsets, axis=1) <= 0.6)
    assert np.abs(offsets[:, 0]).max() > 0.5  # the sideways range is still covered
    disk = np.array([sample_throw(ThrowConfig(), base, np.random.default_rng(s)).aim_offset_in_plane for s in range(200)])
    assert np.abs(disk[:, 1]).max() > 0.4
    with pytest.raises(ValueError, match="vertical_max"):
        ThrowConfig(vertical_max=0.0)
