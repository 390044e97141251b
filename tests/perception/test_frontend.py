"""End to end: a ball thrown past the robot's camera gives the right impact point."""

import numpy as np
import pytest

from legged_catch.perception import Frontend, FrontendConfig
from legged_catch.perception.ballistic_fit import BallisticFitConfig
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.synthetic import SyntheticScene, simulate_events
from tests.perception.scenes import ROTATION_RAD_S, TEST_CAMERA

GRAVITY = np.array([0.0, 0.0, -9.81])
# Camera looking along world +y (to the robot's left), world z up: columns are the camera axes.
R_WORLD_C0 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
BALL_P0 = np.array([1.2, 2.5, 0.3])
BALL_V0 = np.array([-6.0, 0.0, 1.5])
T_WORLD_BASE = np.eye(4)
T_WORLD_BASE[:3, 3] = (0.0, 0.3, -0.4)
STEP_US = 5_000


def _true_impact():
    """Closed form: the level base's plane is world x = 0."""
    t_imp = -BALL_P0[0] / BALL_V0[0]
    return BALL_P0 + BALL_V0 * t_imp + 0.5 * GRAVITY * t_imp**2 - T_WORLD_BASE[:3, 3], t_imp


@pytest.fixture(scope="session")
def sideways_throw():
    scene = SyntheticScene(
        TEST_CAMERA, duration_s=0.3, gyro_rad_s=ROTATION_RAD_S, ball_p0=tuple(R_WORLD_C0.T @ BALL_P0),
        ball_v0=tuple(R_WORLD_C0.T @ BALL_V0), gravity=tuple(R_WORLD_C0.T @ GRAVITY), step_s=5e-4,
    )
    return scene, simulate_events(scene)


def _feed(frontend, scene, events, t_offset_us=0, until_us=None):
    """Push events, IMU and poses in 5 ms steps and return the estimates per update time."""
    estimates = {}
    until_us = until_us or int(scene.duration_s * 1e6)
    for t in range(STEP_US, until_us + 1, STEP_US):
        keep = (events.t_us > t - STEP_US) & (events.t_us <= t)
        frontend.push_events(events.x[keep], events.y[keep], events.t_us[keep] + t_offset_us, events.p[keep])
        frontend.push_imu(t + t_offset_us, scene.gyro_rad_s, -9.81 * (R_WORLD_C0.T @ [0, 0, 1.0]))
        T_world_camera = np.eye(4)
        T_world_camera[:3, :3] = R_WORLD_C0 @ scene.camera_rotation(t * 1e-6)
        frontend.push_pose(t + t_offset_us, T_world_camera, T_WORLD_BASE)
        estimates[t] = frontend.update(t + t_offset_us)
    return estimates


def _frontend(gravity_fit: bool = BallisticFitConfig.enabled):
    # Half-VGA test camera: the 10 cm ball is 12 px wide at 2.5 m, below the VGA default of 16 px.
    return Frontend(FrontendConfig(camera=TEST_CAMERA, ball_diameter=0.10, depth=DepthConfig(min_size_px=8), ballistic=BallisticFitConfig(enabled=gravity_fit)))


@pytest.mark.parametrize("gravity_fit", [True, False])
def test_impact_point_within_net_radius(sideways_throw, gravity_fit):
    scene, events = sideways_throw
    estimates = _feed(_frontend(gravity_fit), scene, events)
    truth, t_imp = _true_impact()
    final = estimates[max(estimates)]
    assert final.impact_point_base is not None
    error = np.linalg.norm(final.impact_point_base - truth)
    assert error < 0.15, f"impact error {error:.3f} m: {final.impact_point_base} vs {truth}"
    # The detections are world points on the true parabola (depth from size: a few cm off).
    t_last = max(estimates)
    truth_last = R_WORLD_C0 @ scene.ball_position(t_last * 1e-6)
    assert np.linalg.norm(final.detections[-1] - truth_last) < 0.3
    # Monocular depth from a 12 px ball is noisy and the first detections are the worst, so the
    # estimate converges while the ball flies; when the ball reaches the plane it is usable.
    at_impact = estimates[int(round(t_imp * 1e6))]
    assert np.linalg.norm(at_impact.impact_point_base - truth) < 0.3
    assert at_impact.time_to_impact_s == pytest.approx(0.0, abs=0.03)
    assert estimates[160_000].time_to_impact_s == pytest.approx(t_imp - 0.16, abs=0.03)
    p0, v0, t0_us = final.trajectory
    np.testing.assert_allclose(v0, BALL_V0 + GRAVITY * t0_us * 1e-6, atol=1.5)


def test_new_throw_resets_detections_and_median(sideways_throw):
    scene, events = sideways_throw
    frontend = _frontend()
    first = _feed(frontend, scene, events)
    assert len(first[max(first)].detections) > 10
    # A second throw after 60 ms without the ball (no events at all): the first estimates go.
    second = _feed(frontend, scene, events, t_offset_us=int(scene.duration_s * 1e6) + 60_000, until_us=60_000)
    counts = [len(e.detections) for e in second.values()]
    assert min(counts) <= 2, f"detections were not reset: {counts}"
    assert counts[-1] < len(first[max(first)].detections)
