"""Frontend runs on the synthetic test throws, recorded as reference outputs for regression tests.

``python -m tests.perception.reference_runs`` (with ``PYTHONPATH=$PWD``) writes
``tests/perception/data/frontend_reference.npz`` from the code in the working tree; the file in
the repository was written by the frontend before the incremental timestamp image (issue 21), so
that the tests compare every later frontend with that one's output.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from legged_catch.perception import CameraModel, Frontend, FrontendConfig
from legged_catch.perception.depth import DepthConfig
from legged_catch.perception.synthetic import SyntheticScene, simulate_events
from tests.perception.scenes import ROTATION_RAD_S, TEST_CAMERA

REFERENCE_PATH = Path(__file__).parent / "data" / "frontend_reference.npz"
GRAVITY = np.array([0.0, 0.0, -9.81])
# Camera looking along world +y (to the robot's left), world z up: columns are the camera axes.
R_WORLD_C0 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
T_WORLD_BASE = np.eye(4)
T_WORLD_BASE[:3, 3] = (0.0, 0.3, -0.4)
STEP_US = 5_000
# name -> (ball p0, ball v0 in the world, camera rate): the end-to-end throw of test_frontend, and
# the same throw seen by a camera that sways three times faster.
THROWS = {
    "sideways": ((1.2, 2.5, 0.3), (-6.0, 0.0, 1.5), ROTATION_RAD_S),
    "sideways_fast_sway": ((1.2, 2.5, 0.3), (-6.0, 0.0, 1.5), tuple(3.0 * w for w in ROTATION_RAD_S)),
}
# Not recorded: the same throw 1 m closer to the camera, for lenses with fewer pixels per degree.
WIDE_LENS_THROW = ((1.2, 1.5, 0.3), (-6.0, 0.0, 1.5), ROTATION_RAD_S)


def throw_scene(name: str, duration_s: float = 0.3, camera: CameraModel = TEST_CAMERA) -> SyntheticScene:
    """The synthetic scene of throw ``name`` (world positions turned into the c0 camera frame)."""
    p0, v0, gyro = WIDE_LENS_THROW if name == "wide_lens" else THROWS[name]
    return SyntheticScene(
        camera, duration_s=duration_s, gyro_rad_s=gyro, ball_p0=tuple(R_WORLD_C0.T @ np.asarray(p0)),
        ball_v0=tuple(R_WORLD_C0.T @ np.asarray(v0)), gravity=tuple(R_WORLD_C0.T @ GRAVITY), step_s=5e-4,
    )


def test_frontend_config(**overrides) -> FrontendConfig:
    """The half-VGA test camera with the thresholds of the recorded runs: pixels as given (the
    10 cm ball is 12 px wide at 2.5 m, so the size gate is 8 px)."""
    return FrontendConfig(camera=TEST_CAMERA, ball_diameter=0.10, depth=DepthConfig(min_size_px=8), thresholds_at_focal_px=None, **overrides)


test_frontend_config.__test__ = False  # a helper, not a test


def feed(frontend: Frontend, scene: SyntheticScene, events, t_offset_us: int = 0, until_us: int | None = None) -> dict:
    """Push events, IMU and poses in 5 ms steps; the estimate of every update by its time."""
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


def run_summary(estimates: dict) -> dict[str, np.ndarray]:
    """Per update: the impact estimate, the time to impact and the newest detection (NaN: none)."""
    impact, time_to_impact, newest, previous = [], [], [], None
    for t in sorted(estimates):
        estimate = estimates[t]
        impact.append(estimate.impact_point_base if estimate.impact_point_base is not None else np.full(3, np.nan))
        time_to_impact.append(np.nan if estimate.time_to_impact_s is None else estimate.time_to_impact_s)
        point = estimate.detections[-1] if len(estimate.detections) else None
        is_new = point is not None and (previous is None or not np.array_equal(point, previous))
        newest.append(point if is_new else np.full(3, np.nan))
        previous = point
    return {"t_us": np.array(sorted(estimates)), "impact": np.array(impact), "time_to_impact": np.array(time_to_impact), "detection": np.array(newest)}


def main() -> None:
    arrays = {}
    for name in THROWS:
        scene = throw_scene(name)
        summary = run_summary(feed(Frontend(test_frontend_config()), scene, simulate_events(scene)))
        arrays.update({f"{name}/{key}": value for key, value in summary.items()})
        print(f"{name}: {np.isfinite(summary['detection'][:, 0]).sum()} detections, final impact {summary['impact'][-1]}")
    REFERENCE_PATH.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(REFERENCE_PATH, **arrays)
    print(f"wrote {REFERENCE_PATH}")


if __name__ == "__main__":
    main()
