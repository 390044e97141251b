"""Whole-throw simulation: determinism, sensible output, file round trip and clear errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from legged_catch.eventsim.camera import CameraConfig
from legged_catch.eventsim.event_model import EventModelConfig
from legged_catch.eventsim.recording import Recording
from legged_catch.eventsim.scene import ClutterConfig, LightConfig, SceneConfig
from legged_catch.eventsim.simulator import simulate_throw
from legged_catch.eventsim.throw import ThrowConfig


def test_same_seed_gives_the_same_events(small_config, small_recording):
    again, _ = simulate_throw(small_config, seed=3)
    for key in ("events_x", "events_y", "events_t_us", "events_p", "imu_gyro_rad_s", "release_velocity"):
        np.testing.assert_array_equal(getattr(again, key), getattr(small_recording, key))
    other, _ = simulate_throw(small_config, seed=4)
    assert not np.array_equal(other.release_velocity, small_recording.release_velocity)


def test_recording_content_is_plausible(small_recording):
    r = small_recording
    events = r.events
    assert len(events) > 10_000
    assert events.x.dtype == np.uint16 and events.t.dtype == np.int64 and events.p.dtype == np.int8
    assert set(np.unique(events.p)) == {-1, 1}
    assert np.all(np.diff(events.t) >= 0) and events.t[-1] <= r.pose_t_us[-1] + 20_000
    imu_rate = 1e6 / np.median(np.diff(r.imu_t_us))
    assert imu_rate == pytest.approx(800.0)
    # The accelerometer of a nearly still camera reads gravity's magnitude.
    assert np.linalg.norm(r.imu_acc_m_s2.mean(axis=0)) == pytest.approx(9.81, abs=0.2)
    np.testing.assert_allclose(r.T_world_camera[0], r.T_world_base[0] @ r.T_base_camera, atol=1e-12)
    assert 11.9 < float(r.speed) < 12.1


def test_ball_region_fires_events_after_release(small_recording):
    """Events near the ball's projected track outnumber those elsewhere once it flies."""
    r = small_recording
    from legged_catch.eventsim.camera import PixelRays

    camera = CameraConfig(width=int(r.camera_size[0]), height=int(r.camera_size[1]), fx=r.camera_intrinsics[0], fy=r.camera_intrinsics[1], cx=r.camera_intrinsics[2], cy=r.camera_intrinsics[3])
    rays = PixelRays(camera)
    index = np.searchsorted(r.pose_t_us, r.release_t_us + 100_000)
    center = np.linalg.inv(r.T_world_camera[index]) @ np.append(r.ball_position_world[index], 1.0)
    pixel = rays.project(center[None, :3])[0]
    window = np.abs(r.events_t_us - r.pose_t_us[index]) < 2_000
    near = window & (np.hypot(r.events_x - pixel[0], r.events_y - pixel[1]) < 4)
    density_near = near.sum() / (np.pi * 16)
    density_all = window.sum() / (camera.width * camera.height)
    assert density_near > 5 * density_all


def test_save_and_load_round_trip(small_recording, tmp_path):
    path = small_recording.save(tmp_path / "throw.npz")
    loaded = Recording.load(path)
    np.testing.assert_array_equal(loaded.events_t_us, small_recording.events_t_us)
    np.testing.assert_array_equal(loaded.T_world_base, small_recording.T_world_base)
    assert loaded.crossing_deviation == pytest.approx(small_recording.crossing_deviation)


def test_malformed_recordings_are_refused(small_recording, tmp_path):
    with pytest.raises(FileNotFoundError, match="no recording"):
        Recording.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match="missing"):
        Recording.load(tmp_path / "other.npz")
    fields = dict(vars(small_recording))
    with pytest.raises(ValueError, match="events_p"):
        Recording(**{**fields, "events_p": np.zeros_like(fields["events_p"])})
    with pytest.raises(ValueError, match="NaN"):
        Recording(**{**fields, "release_velocity": np.array([np.nan, 0.0, 0.0])})
    with pytest.raises(ValueError, match="rows"):
        Recording(**{**fields, "events_y": fields["events_y"][:-1]})


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: SceneConfig(room_min=(0, 0, 0), room_max=(5, -1, 3)), "room_max"),
        (lambda: SceneConfig(ball_radius=-0.05), "ball_radius"),
        (lambda: SceneConfig(texel_size=float("nan")), "texel_size"),
        (lambda: LightConfig(ambient=0.0, diffuse=0.0), "black"),
        (lambda: ClutterConfig(count=-1), "clutter count"),
        (lambda: CameraConfig(cx=700.0), "principal point"),
        (lambda: CameraConfig(dist=(0.1, float("nan"), 0, 0, 0)), "dist"),
        (lambda: CameraConfig(width=0), "width"),
        (lambda: EventModelConfig(contrast_threshold_pos=0.0), "contrast_threshold_pos"),
        (lambda: EventModelConfig(refractory_s=-1e-3), "refractory_s"),
        (lambda: ThrowConfig(speed_range=(15.0, 5.0)), "speed_range"),
        (lambda: ThrowConfig(azimuth_range_deg=(-15.0, 95.0)), "azimuth"),
    ],
)
def test_bad_parameters_raise_clear_errors(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_scenes_that_cannot_hold_the_throw_are_refused(small_config):
    far = replace(small_config, throw=replace(small_config.throw, distance_range=(12.0, 12.0)))
    with pytest.raises(ValueError, match="outside the room"):
        simulate_throw(far, seed=0)
    crowded = replace(small_config, scene=replace(small_config.scene, clutter=ClutterConfig(count=400, size_range=(1.0, 1.5))))
    with pytest.raises(ValueError, match="could place only"):
        simulate_throw(crowded, seed=0)
    with pytest.raises(ValueError, match="seed"):
        simulate_throw(small_config, seed=-1)
