"""The live event camera: events rendered from the poses as they come, the same however the path is cut."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from legged_catch.eventsim.ego_motion import LoggedEgoMotion, ScriptedEgoMotion, ScriptedEgoMotionConfig
from legged_catch.eventsim.event_model import EventModelConfig
from legged_catch.eventsim.live_camera import CameraTrack, LiveEventCamera
from legged_catch.eventsim.simulator import PoseNotYetKnown, simulate_throw
from legged_catch.eventsim.throw import sample_throw
from legged_catch.simrobot.catch_trial import StaticEgoMotion

STEP_S = 0.005  # the sim robot's physics step


def _live_sampling(config):
    """A full frame at every reported pose (the closed loop's setting): each report finalises its events."""
    return replace(config, sampling=replace(config.sampling, full_frame_grid_s=STEP_S, max_interval_s=STEP_S))


def _stream(camera: LiveEventCamera, times, poses):
    batches = [camera.advance(t, pose) for t, pose in zip(times, poses)]
    return {name: np.concatenate([getattr(batch, name) for batch in batches]) for name in "xytp"}


@pytest.mark.parametrize("grid", [False, True])
def test_a_still_camera_sees_what_the_offline_simulation_renders(small_config, grid):
    """The same sampling settings on both sides (today's default, and the closed loop's full frame per step)."""
    quiet = replace(small_config, event_model=EventModelConfig(noise_rate_hz=0.0))  # noise is drawn per ms here
    quiet = _live_sampling(quiet) if grid else quiet
    base = np.eye(4)
    base[2, 3] = 0.55
    aimed = sample_throw(quiet.throw, base, np.random.default_rng(1))
    recording, _ = simulate_throw(quiet, seed=3, aimed=aimed, ego=StaticEgoMotion(base))
    camera_pose = base @ quiet.camera.T_base_camera
    live = LiveEventCamera(quiet, 3, aimed.throw, camera_pose)
    times = np.arange(1, int(recording.duration_s / STEP_S) + 1) * STEP_S
    events = _stream(live, times, [camera_pose] * len(times))
    # The offline run also samples its last instant in full; up to the live camera's final time they agree.
    offline = recording.events_t_us <= live.final_until_s * 1e6
    assert offline.sum() > 1000 and live.final_until_s > recording.duration_s - 0.01
    np.testing.assert_array_equal(events["t"], recording.events_t_us[offline])
    for name, key in (("x", "events_x"), ("y", "events_y"), ("p", "events_p")):
        np.testing.assert_array_equal(events[name], getattr(recording, key)[offline])


@pytest.mark.parametrize("grid", [False, True])
def test_two_half_intervals_give_the_events_of_the_whole_interval(small_config, grid):
    small_config = _live_sampling(small_config) if grid else small_config
    ego = ScriptedEgoMotion(ScriptedEgoMotionConfig().scaled(3.0), np.random.default_rng(0))
    aimed = sample_throw(small_config.throw, ego.nominal_T_world_base(), np.random.default_rng(1))
    T_base_camera = small_config.camera.T_base_camera
    ends = np.arange(1, 46) * 2 * STEP_S
    poses = ego.T_world_base(ends) @ T_base_camera
    start = ego.T_world_base(np.array([0.0]))[0] @ T_base_camera
    whole = _stream(LiveEventCamera(small_config, 3, aimed.throw, start), ends, poses)
    path = CameraTrack(0.0, start)  # the same path, also reported at each interval's middle
    for time, pose in zip(ends, poses):
        path.append(time, pose)
    times = np.sort(np.concatenate([ends, ends - STEP_S]))
    halves = _stream(LiveEventCamera(small_config, 3, aimed.throw, start), times, path(times))
    assert len(whole["t"]) > 10_000 and len(whole["t"]) == len(halves["t"])
    for name in "xytp":
        np.testing.assert_array_equal(halves[name], whole[name])


def test_each_report_finalises_its_events_in_time_order_with_the_sensor_noise(small_config):
    small_config = _live_sampling(small_config)
    camera_pose = np.eye(4)
    camera_pose[:3, :3] = small_config.camera.T_base_camera[:3, :3]
    camera_pose[:3, 3] = (0.4, 0.0, 0.6)
    aimed = sample_throw(small_config.throw, np.eye(4), np.random.default_rng(1))
    live = LiveEventCamera(small_config, 5, aimed.throw, camera_pose)
    events = []
    for time in np.arange(1, 81) * STEP_S:
        batch = live.advance(time, camera_pose)
        assert live.final_until_s == pytest.approx(time) and np.all(batch.t <= time * 1e6)
        events.append(batch.t)
    events = np.concatenate(events)
    assert np.all(np.diff(events) >= 0)
    # Before the release a still camera sees a still scene: every event is background noise, at the sensor's rate.
    camera = small_config.camera
    expected = small_config.event_model.noise_rate_hz * camera.width * camera.height * aimed.throw.release_time
    assert abs((events < aimed.throw.release_time * 1e6).sum() - expected) < 0.2 * expected


def test_the_track_interpolates_like_the_logged_ego_motion_and_refuses_what_it_does_not_know():
    poses = np.tile(np.eye(4), (3, 1, 1))
    poses[1, :3, :3] = LoggedEgoMotion(np.array([0.0, 1.0]), poses[:2]).T_world_base(np.array([0.0]))[0, :3, :3]
    poses[1, :3, 3], poses[2, :3, 3] = (0.1, 0.0, 0.0), (0.1, 0.2, 0.0)
    from scipy.spatial.transform import Rotation

    poses[2, :3, :3] = Rotation.from_euler("zyx", [20, -5, 3], degrees=True).as_matrix()
    track = CameraTrack(0.0, poses[0])
    for time, pose in zip((0.005, 0.010), poses[1:]):
        track.append(time, pose)
    logged = LoggedEgoMotion(np.array([0.0, 0.005, 0.010]), poses)
    queries = np.array([0.0, 0.002, 0.005, 0.0075, 0.010])
    np.testing.assert_allclose(track(queries), logged.T_world_base(queries), atol=1e-12)
    with pytest.raises(PoseNotYetKnown, match="known up to 0.010000 s"):
        track(np.array([0.0101]))
    with pytest.raises(ValueError, match="increasing times"):
        track.append(0.010, poses[2])
    with pytest.raises(ValueError, match="finite 4x4"):
        track.append(0.015, np.full((4, 4), np.nan))
