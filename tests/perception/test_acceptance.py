"""Implausible trajectory fits are never published and never reach the median filter."""

from dataclasses import replace

import numpy as np
import pytest

from legged_catch.perception import Frontend, FrontendConfig
from legged_catch.perception.acceptance import AcceptanceConfig, rejection_reason
from legged_catch.perception.impact import MedianImpactFilter
from legged_catch.perception.trajectory import Trajectory
from tests.perception.scenes import TEST_CAMERA

# Camera at the base, looking along world +x (the throw comes from there): columns are the
# camera axes (x right = -y world, y down = -z world, z forward = +x world).
R_WORLD_CAMERA = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
T_WORLD_BASE = np.eye(4)
# A slow lob (6 m/s) from 3.75 m, as in the simulated throw where the plain refit found v_x ~ 0.
LOB = Trajectory(np.array([3.75, -0.9, 1.05]), np.array([-5.0, 0.68, 3.25]), 0)
STEP_US = 10_000
TRACK_US = 280_000  # then the ball leaves the field of view
NO_GATES = AcceptanceConfig(min_inliers=2, min_span_s=0.0, max_impact_distance_m=np.inf, max_time_to_impact_s=np.inf)


def _noisy_detections(seed: int) -> dict[int, np.ndarray]:
    """Camera-frame ball centres every 10 ms: 1 cm bearing noise, 0.25 m depth noise."""
    rng = np.random.default_rng(seed)
    detections = {}
    for t in range(STEP_US, TRACK_US + 1, STEP_US):
        in_camera = R_WORLD_CAMERA.T @ LOB.position(t)
        detections[t] = in_camera + rng.normal(size=3) * [0.01, 0.01, 0.25]
    return detections


def _replay(detections: dict[int, np.ndarray], acceptance: AcceptanceConfig):
    """Run the frontend's back end on scripted detections; return the estimates and every median push."""
    pushed = []
    push = MedianImpactFilter.push
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(MedianImpactFilter, "push", lambda self, value: (pushed.append(np.array(value)), push(self, value))[1])
        patch.setattr(Frontend, "_detect", lambda self, image, t_start, t_end, T_world_camera: (detections.get(t_end), float("nan")))
        frontend = Frontend(FrontendConfig(camera=TEST_CAMERA, min_events=0, acceptance=acceptance))
        T_world_camera = np.eye(4)
        T_world_camera[:3, :3] = R_WORLD_CAMERA
        estimates = []
        for t in range(STEP_US, TRACK_US + 100_000, STEP_US):
            frontend.push_pose(t, T_world_camera, T_WORLD_BASE)
            estimates.append(frontend.update(t))
    return estimates, pushed


def _true_impact() -> np.ndarray:
    t_imp = -LOB.p0[0] / LOB.v0[0]  # level base at the origin: the plane is x = 0
    return LOB.position(t_imp * 1e6)


@pytest.fixture(scope="module")
def lob_runs():
    """Eight noisy lobs, each replayed without and with the gates."""
    seeds = range(8)
    return [(_replay(_noisy_detections(s), NO_GATES), _replay(_noisy_detections(s), AcceptanceConfig())) for s in seeds]


def test_without_gates_noisy_lobs_put_wild_impacts_into_the_median(lob_runs):
    limit = AcceptanceConfig().max_impact_distance_m
    wild = [max(np.linalg.norm(p) for p in pushed) > limit for (_, pushed), _ in lob_runs]
    assert sum(wild) >= 3, "the scenario no longer exercises the gates"


def test_noisy_slow_lobs_publish_only_plausible_impacts(lob_runs):
    config = AcceptanceConfig()
    final_errors = []
    for _, (estimates, pushed) in lob_runs:
        assert pushed and all(np.linalg.norm(p) <= config.max_impact_distance_m for p in pushed)
        published = [e.impact_point_base for e in estimates if e.impact_point_base is not None]
        assert published and all(np.linalg.norm(p) <= config.max_impact_distance_m for p in published)
        assert all(e.time_to_impact_s is None or e.time_to_impact_s <= config.max_time_to_impact_s for e in estimates)
        final_errors.append(np.linalg.norm(published[-1] - _true_impact()))
    # Monocular depth noise of 0.25 m over 0.28 s still leaves single throws off by decimetres.
    assert np.median(final_errors) < 0.3, final_errors


def test_few_early_points_publish_nothing():
    detections = {t: p for t, p in _noisy_detections(0).items() if t <= 50_000}  # 5 points over 40 ms
    estimates, pushed = _replay(detections, AcceptanceConfig())
    assert pushed == []
    assert all(e.impact_point_base is None and e.trajectory is None and e.time_to_impact_s is None for e in estimates)


def test_rejection_reasons_name_the_failed_gate():
    config = AcceptanceConfig(min_inliers=4, min_span_s=0.05, max_impact_distance_m=3.0, max_time_to_impact_s=2.0)
    times = np.arange(6) * 20_000
    near = np.array([0.0, 0.2, 0.5])
    assert rejection_reason(times, near, 0.4, config) is None
    assert "inliers" in rejection_reason(times[:3], near, 0.4, config)
    assert "span" in rejection_reason(np.arange(6) * 5_000, near, 0.4, config)
    assert "crossing" in rejection_reason(times, None, None, config)
    assert "from the base" in rejection_reason(times, np.array([0.0, 2.0, -47.0]), 0.4, config)
    assert "time to impact" in rejection_reason(times, near, 2.5, config)
    assert "time to impact" in rejection_reason(times, near, -0.1, config)
    assert "from the base" in rejection_reason(times, np.array([np.nan, 0.0, 0.0]), 0.4, config)


@pytest.mark.parametrize("field, value", [("min_inliers", 1), ("min_span_s", -0.1), ("max_impact_distance_m", np.nan), ("max_time_to_impact_s", -1.0)])
def test_bad_acceptance_config_is_refused(field, value):
    with pytest.raises(ValueError, match=field):
        replace(AcceptanceConfig(), **{field: value})


def test_early_gate_publishes_a_confident_fit_with_few_inliers():
    early = AcceptanceConfig(early_max_impact_sigma_m=0.1, early_min_inliers=4, early_min_span_s=0.02)
    four = np.array([0, 10_000, 20_000, 30_000])
    assert rejection_reason(four, np.zeros(3), 0.3, early, impact_sigma_m=0.05) is None
    assert rejection_reason(four, np.zeros(3), 0.3, early, impact_sigma_m=0.2) == "4 inliers < 6"
    assert rejection_reason(four, np.zeros(3), 0.3, early, impact_sigma_m=None) == "4 inliers < 6"
    assert rejection_reason(four, np.zeros(3), 0.3, AcceptanceConfig(early_max_impact_sigma_m=0.0), impact_sigma_m=0.0) == "4 inliers < 6"  # 0: off
    assert rejection_reason(four[:3], np.zeros(3), 0.3, early, impact_sigma_m=0.05) == "3 inliers < 6"
    # The plausibility gates still hold for an early fit.
    assert "from the base" in rejection_reason(four, np.array([5.0, 0.0, 0.0]), 0.3, early, impact_sigma_m=0.05)
